"""A payload carried at the foot (a mass fixed to the foot body)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco

from hyq_mj.effects.base import Effect

if TYPE_CHECKING:
    from hyq_mj.simulator import Simulator


class Payload(Effect):
    """Adds ``mass`` kg at the foot's centre (a point mass: no added rotational inertia about it).

    Args:
      mass: kg, >= 0.
    """

    def __init__(self, mass: float) -> None:
        if not (isinstance(mass, (int, float)) and math.isfinite(mass) and mass >= 0):
            raise ValueError(f"Payload mass must be a finite number >= 0 kg, got {mass!r}")
        self.mass = float(mass)

    def bind(self, sim: "Simulator") -> None:
        add_payload(sim.model, sim.index.foot_body, self.mass)


def add_payload(model: mujoco.MjModel, body: int, mass: float) -> None:
    """Add ``mass`` kg at the origin of ``body`` (whose inertial frame sits there) and update the derived constants."""
    model.body_mass[body] += mass
    mujoco.mj_setConst(model, mujoco.MjData(model))
