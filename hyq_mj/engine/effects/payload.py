"""A payload carried at the foot."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from hyq_mj.engine.effects.base import Effect, Parameter


@dataclasses.dataclass(frozen=True)
class PayloadMass(Effect):
    """``mass`` kg fixed at the foot body's origin (a point mass: no rotational inertia about it); MuJoCo's body
    mass of that row, with its derived constants recomputed (``mj_setConst``)."""

    NAME: ClassVar[str] = "payload_mass"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "mass": Parameter("kg", 0.0, 30.0, 0.2, 0.0, shape="shared", doc="mass at the foot"),
    }
    mass: float = 0.0

    def payload(self) -> float:
        return self.mass
