"""A valve overlap (dead band) differing from the nominal, per valve."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar

from hyq_mj.engine.effects.base import Effect, EffectError, Parameter

if TYPE_CHECKING:
    from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class ValveOverlap(Effect):
    """Changed spool overlap of each valve: ``overlap + size`` and ``overlap_asymmetry + asymmetry``.

    The closed band of eq. 8-9 becomes ``-(o + Δo)(1 - (a + Δa)/2) < z < (o + Δo)(1 + (a + Δa)/2)``
    (``ValveParams.overlaps``; ICRA10 Fig. 4 measures the asymmetry). A worn valve has less overlap (negative
    ``size``).
    """

    NAME: ClassVar[str] = "valve_overlap"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "size": Parameter("1", -0.25, 0.5, 0.02, 0.0, doc="change of the overlap, fraction of spool travel"),
        "asymmetry": Parameter("1", -0.9, 0.9, 0.05, 0.0, doc="change of the overlap asymmetry"),
    }
    size: tuple[float, float] = (0.0, 0.0)
    asymmetry: tuple[float, float] = (0.0, 0.0)

    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        for j, nominal in enumerate(params.valves):
            try:
                changed = dataclasses.replace(nominal, overlap=nominal.overlap + self.size[j],
                                              overlap_asymmetry=nominal.overlap_asymmetry + self.asymmetry[j])
            except ValueError as error:
                raise EffectError(f"valve_overlap on the {('hip', 'knee')[j]}: {error}") from None
            params = params.with_joint(j, valve=changed)
        return params
