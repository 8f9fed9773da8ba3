"""The oil: effective bulk modulus (constant, or with entrained air), tank and vapour pressure."""

from __future__ import annotations

import dataclasses

from hyq_mj import _validate
from hyq_mj._jit import jit


@dataclasses.dataclass(frozen=True)
class FluidParams:
    """Properties of the hydraulic oil, SI units. All pressures are absolute.

    Attributes:
      bulk_modulus: effective bulk modulus beta_eff in Pa (paper Table 1: 3.0e8, identified; hose elasticity and
        entrained air included).
      tank_pressure: return (tank) pressure P_T in Pa absolute (estimate: atmospheric, 1.0e5).
      vapour_pressure: lowest pressure a chamber can reach, in Pa absolute. Below it the oil cavitates; the model
        clamps the pressure there (estimate: 2.0e3, of the order of the vapour pressure of mineral oil).
    """

    bulk_modulus: float = 3.0e8
    tank_pressure: float = 1.0e5
    vapour_pressure: float = 2.0e3

    def __post_init__(self) -> None:
        if not (_validate.number(self.bulk_modulus) and 1e6 <= self.bulk_modulus <= 2.5e9):
            raise ValueError(f"FluidParams.bulk_modulus must lie in [1e6, 2.5e9] Pa (a mineral oil's is at most about "
                             f"2e9, less with hoses and air), got {self.bulk_modulus!r}")
        _validate.positive(self, "tank_pressure", "Pa")
        _validate.positive(self, "vapour_pressure", "Pa")
        _validate.less_than(self, "vapour_pressure", "tank_pressure")


@jit
def entrained_air_bulk_modulus(p: float, beta: float, fraction: float, index: float, p_ref: float) -> float:
    """Effective bulk modulus, Pa, of oil carrying undissolved air, at absolute pressure ``p`` (Pa).

    Oil (bulk modulus ``beta``) and air bubbles in series: with the air's volume fraction ``fraction`` at the
    reference pressure ``p_ref`` and the polytropic law ``p V^n = const`` (``index`` n, 1 isothermal to 1.4
    adiabatic), the air volume per oil volume at ``p`` is ``x = fraction / (1 - fraction) · (p_ref / p)^(1/n)`` and

        β_e = β (1 + x) / (1 + x β / (n p))

    (the series-compliance model of Yu, Chen and Lu, J. Dyn. Sys. 116 (1994) 146, in the form reviewed by
    Gholizadeh, Burton and Schoenau, Int. J. Fluid Power 12 (2011)). ``fraction = 0`` gives ``beta`` exactly; at
    low pressure the air dominates and β_e falls by orders of magnitude.
    """
    x = fraction / (1.0 - fraction) * (p_ref / p) ** (1.0 / index)
    return beta * (1.0 + x) / (1.0 + x * beta / (index * p))


@jit
def released_air_bulk_modulus(p: float, beta: float, fraction: float, index: float, p_ref: float,
                              saturation: float) -> float:
    """Effective bulk modulus, Pa, of oil whose air dissolves under pressure (Henry's law, as in the air-release
    models reviewed by Gholizadeh et al. 2011): the free air's volume fraction falls linearly from ``fraction`` at
    ``p_ref`` to none at the ``saturation`` pressure (Pa absolute) and stays dissolved above it; the free air is then
    compressed as in ``entrained_air_bulk_modulus``. Below saturation softer and differently shaped than that law,
    above it exactly ``beta``."""
    free = fraction * min(max((saturation - p) / (saturation - p_ref), 0.0), 1.0)
    if free <= 0.0:
        return beta
    return entrained_air_bulk_modulus(p, beta, free, index, p_ref)
