"""The extension point: an ``Effect`` adds forces, flows or a sensor model to the simulator.

The simulator calls only the hooks an effect overrides, so an unused hook costs nothing:

- ``bind(sim)``: once, when the simulator is built; may change ``sim.model`` (a payload mass, say).
- ``reset(sim)``: at every ``Simulator.reset``; clear internal state here.
- ``force(sim)``: extra cylinder forces, N, shape (2,) (hip, knee), positive extending, added to the hydraulic
  force for the next MuJoCo step.
- ``flow(sim)``: extra flows into the chambers, ``(q, dq_dp)``, both shape (2, 2) indexed [joint, chamber]
  (chamber 0 = A, piston side; 1 = B, rod side): ``q`` in m³/s and its derivative with respect to the chamber's own
  pressure in m³/(s·Pa). The hydraulic step treats ``dq_dp`` implicitly, so a stiff leak stays stable.
- ``after_step(sim)``: once at the end of every control step (1 ms); record what a sensor model needs.
- ``sense(sim, readings)``: turn the true ``Readings`` into what a sensor reports (delay, noise, quantisation).

Hooks run once per MuJoCo step (``force``, ``flow``) or per read-out (``sense``), in the order the effects were
given. Effects hold their own state; nothing is shared between simulators.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hyq_mj.simulator import Simulator


@dataclasses.dataclass(frozen=True)
class Readings:
    """What the leg's sensors report at one instant, SI units.

    Attributes:
      time: s.
      q: (2,) joint angles (hip, knee), rad, model convention (encoders).
      dq: (2,) joint velocities, rad/s.
      pressures: (2, 2) chamber pressures [joint, chamber A/B], Pa absolute.
      supply_pressure: Pa absolute.
    """

    time: float
    q: np.ndarray
    dq: np.ndarray
    pressures: np.ndarray
    supply_pressure: float


class Effect:
    """Base class of model extensions; override the hooks you need (see the module docstring)."""

    def bind(self, sim: "Simulator") -> None:
        """Called once when the simulator is built."""

    def reset(self, sim: "Simulator") -> None:
        """Called at every reset, after the simulator's own state is set."""

    def force(self, sim: "Simulator") -> np.ndarray:
        """Extra cylinder forces (2,), N, positive extending."""
        raise NotImplementedError

    def flow(self, sim: "Simulator") -> tuple[np.ndarray, np.ndarray]:
        """Extra chamber inflows (2, 2), m³/s, and their pressure derivatives (2, 2), m³/(s·Pa)."""
        raise NotImplementedError

    def after_step(self, sim: "Simulator") -> None:
        """Called at the end of every control step."""
        raise NotImplementedError

    def sense(self, sim: "Simulator", readings: Readings) -> Readings:
        """The readings as a sensor reports them."""
        raise NotImplementedError


def overrides(effect: Effect, hook: str) -> bool:
    """Whether ``effect`` implements ``hook`` itself rather than inheriting the base class's."""
    return getattr(type(effect), hook) is not getattr(Effect, hook)
