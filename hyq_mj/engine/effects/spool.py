"""A valve spool slower or less damped than the nominal."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar

from hyq_mj.engine.effects.base import Effect, EffectError, Parameter

if TYPE_CHECKING:
    from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class SpoolBandwidth(Effect):
    """Each valve's spool natural frequency and damping ratio as multiples of the nominal (paper eq. 5: the
    second-order spool-solenoid model; its transition is recomputed exactly for the changed values)."""

    NAME: ClassVar[str] = "spool_bandwidth"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "frequency": Parameter("1", 0.1, 4.0, 0.05, 1.0, doc="spool natural frequency over its nominal"),
        "damping": Parameter("1", 0.1, 4.0, 0.05, 1.0, fit=False, doc="spool damping ratio over its nominal"),
    }
    frequency: tuple[float, float] = (1.0, 1.0)
    damping: tuple[float, float] = (1.0, 1.0)

    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        for j, nominal in enumerate(params.valves):
            try:
                changed = dataclasses.replace(nominal, spool_frequency=nominal.spool_frequency * self.frequency[j],
                                              spool_damping=nominal.spool_damping * self.damping[j])
            except ValueError as error:
                raise EffectError(f"spool_bandwidth on the {('hip', 'knee')[j]}: {error}") from None
            params = params.with_joint(j, valve=changed)
        return params
