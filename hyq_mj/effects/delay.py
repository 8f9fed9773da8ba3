"""A transport delay on the sensor read-outs (acquisition, filtering, bus latency)."""

from __future__ import annotations

import collections
import dataclasses

from typing import TYPE_CHECKING

from hyq_mj import _validate
from hyq_mj.effects.base import Effect, Readings, overrides

if TYPE_CHECKING:
    from hyq_mj.simulator import Simulator


class SensorDelay(Effect):
    """Report the true readings of ``steps`` control steps ago (1 ms each); until then, those at reset.

    It delays the true signals, so it must come before any other sensor effect (noise, quantisation), which then
    act on the delayed readings; binding it after one is a ``ValueError``.

    Args:
      steps: the delay in control steps, >= 0.
    """

    def __init__(self, steps: int) -> None:
        self.steps = _validate.whole(steps, "SensorDelay steps", 0)
        self._history: collections.deque[Readings] = collections.deque(maxlen=self.steps + 1)

    def bind(self, sim: "Simulator") -> None:
        for effect in sim.effects:
            if effect is self:
                break
            if overrides(effect, "sense"):
                raise ValueError(f"SensorDelay must come before the sensor effect {type(effect).__name__}: it delays "
                                 "the true signals")

    def reset(self, sim: "Simulator") -> None:
        self._history.clear()
        self._history.append(sim.truth())

    def after_step(self, sim: "Simulator") -> None:
        self._history.append(sim.truth())

    def sense(self, sim: "Simulator", readings: Readings) -> Readings:
        return dataclasses.replace(self._history[0], time=readings.time)
