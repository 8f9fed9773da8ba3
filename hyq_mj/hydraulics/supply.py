"""The shared supply of eq. 1-4: a fixed-displacement pump, a relief valve and the compliant supply line."""

from __future__ import annotations

import dataclasses
import math

from hyq_mj import _validate
from hyq_mj._jit import jit


@dataclasses.dataclass(frozen=True)
class SupplyParams:
    """Gear pump with relief valve feeding both valves, SI units, pressures absolute.

    Attributes:
      pump_flow: Q_P, the pump's delivery in m³/s (paper Table 1: 1.0e-4, i.e. 6 l/min).
      cracking_pressure: P_Cr of the relief valve, Pa (paper Table 1: 1.6e7).
      override: k_rv of eq. 4, Pa·s/m³: the pressure rise above cracking per unit relief flow (estimate: 1.6e10,
        a 10 % override at full pump flow).
      relief_transition: width in Pa of the smooth onset of the relief flow around P_Cr (estimate: 1.0e5).
      line_volume: oil volume of the line from the pump to the relief valve and the valves' P ports, m³, the
        V_hose of eq. 3 (estimate: 1.4e-4, about 2 m of 3/8 in hose; the rig's 0.5 l accumulator is not modelled,
        as in the paper).
    """

    pump_flow: float = 1.0e-4
    cracking_pressure: float = 1.6e7
    override: float = 1.6e10
    relief_transition: float = 1.0e5
    line_volume: float = 1.4e-4

    def __post_init__(self) -> None:
        _validate.non_negative(self, "pump_flow", "m³/s")
        _validate.positive(self, "cracking_pressure", "Pa")
        _validate.positive(self, "override", "Pa·s/m³")
        _validate.positive(self, "relief_transition", "Pa")
        _validate.positive(self, "line_volume", "m³")


@jit
def relief_flow(p_s: float, cracking: float, override: float, transition: float) -> tuple[float, float]:
    """Relief-valve flow (eq. 4) and its derivative with respect to the supply pressure.

    ``Q_rv = (w / k_rv) · softplus((P_S - P_Cr) / w)``: zero well below cracking, ``(P_S - P_Cr) / k_rv`` well
    above it, with a smooth onset of width ``w = transition``.

    Returns:
      ``(Q_rv, dQ_rv/dP_S)`` in m³/s and m³/(s·Pa).
    """
    s = (p_s - cracking) / transition
    if s > 30.0:
        return (p_s - cracking) / override, 1.0 / override
    e = math.exp(s)
    return transition / override * math.log1p(e), e / (1.0 + e) / override
