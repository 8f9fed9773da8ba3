"""A transport delay on the sensor read-outs (acquisition, filtering, bus latency)."""

from __future__ import annotations

import collections
import dataclasses

from hyq_mj.effects.base import Effect, Readings


class SensorDelay(Effect):
    """Report the true readings of ``steps`` control steps ago (1 ms each); until then, those at reset.

    Args:
      steps: the delay in control steps, >= 0.
    """

    def __init__(self, steps: int) -> None:
        if not (isinstance(steps, int) and steps >= 0):
            raise ValueError(f"SensorDelay steps must be a whole number >= 0, got {steps!r}")
        self.steps = steps
        self._history: collections.deque[Readings] = collections.deque(maxlen=steps + 1)

    def reset(self, sim) -> None:
        self._history.clear()
        self._history.append(sim.truth())

    def after_step(self, sim) -> None:
        self._history.append(sim.truth())

    def sense(self, sim, readings: Readings) -> Readings:
        return dataclasses.replace(self._history[0], time=readings.time)
