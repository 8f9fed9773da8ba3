"""A supply that droops: less pump delivery, a lower relief setting."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar

from hyq_mj.engine.effects.base import Effect, EffectError, Parameter

if TYPE_CHECKING:
    from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class SupplyDroop(Effect):
    """Pump delivery as a multiple of the nominal ``SupplyParams.pump_flow`` (a worn pump, a slower motor) and a
    shifted relief cracking pressure (eq. 1-4): the supply pressure sags when both valves draw flow."""

    NAME: ClassVar[str] = "supply_droop"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "pump_flow": Parameter("1", 0.05, 2.0, 0.05, 1.0, shape="shared", doc="pump delivery over its nominal"),
        "relief": Parameter("Pa", -1.4e7, 5e6, 2e5, 0.0, shape="shared", doc="change of the cracking pressure"),
    }
    pump_flow: float = 1.0
    relief: float = 0.0

    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        s = params.supply
        try:
            supply = dataclasses.replace(s, pump_flow=s.pump_flow * self.pump_flow,
                                         cracking_pressure=s.cracking_pressure + self.relief)
            return dataclasses.replace(params, supply=supply)
        except ValueError as error:
            raise EffectError(f"supply_droop: {error}") from None
