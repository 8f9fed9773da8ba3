"""The oil: effective bulk modulus, density, tank and vapour pressure."""

from __future__ import annotations

import dataclasses

from hyq_mj import _validate


@dataclasses.dataclass(frozen=True)
class FluidParams:
    """Properties of the hydraulic oil, SI units. All pressures are absolute.

    Attributes:
      bulk_modulus: effective bulk modulus beta_eff in Pa (paper Table 1: 3.0e8, identified; hose elasticity and
        entrained air included).
      density: oil density in kg/m³ (paper Table 1: 860, ISO VG 46).
      tank_pressure: return (tank) pressure P_T in Pa absolute (estimate: atmospheric, 1.0e5).
      vapour_pressure: lowest pressure a chamber can reach, in Pa absolute. Below it the oil cavitates; the model
        clamps the pressure there (estimate: 2.0e3, of the order of the vapour pressure of mineral oil).
    """

    bulk_modulus: float = 3.0e8
    density: float = 860.0
    tank_pressure: float = 1.0e5
    vapour_pressure: float = 2.0e3

    def __post_init__(self) -> None:
        _validate.positive(self, "bulk_modulus", "Pa")
        _validate.positive(self, "density", "kg/m³")
        _validate.positive(self, "tank_pressure", "Pa")
        _validate.positive(self, "vapour_pressure", "Pa")
        _validate.less_than(self, "vapour_pressure", "tank_pressure")
