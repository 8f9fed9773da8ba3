"""The asymmetric cylinder and its hoses: areas, chamber volumes, hydraulic force (eq. 12), cross-piston leakage."""

from __future__ import annotations

import dataclasses
import math

from hyq_mj import _validate
from hyq_mj._jit import jit


@dataclasses.dataclass(frozen=True)
class CylinderParams:
    """Hoerbiger LB6-1610-0070-4M cylinder with its valve-to-cylinder hoses, SI units.

    Chamber A is the piston (cap) side, chamber B the rod (ring) side. The piston position x runs from 0 (fully
    retracted) to ``stroke``; the model takes x from the length of the cylinder's tendon in the MJCF (pin-to-pin
    length minus the closed length), so the geometry has one source.

    Attributes:
      piston_diameter: m (paper Table 1: 1.6e-2).
      rod_diameter: m (paper Table 1: 1.0e-2).
      stroke: m (paper Table 1: 7.0e-2). Must equal the span of the cylinder tendon's range in the MJCF.
      hose_diameter: internal diameter of each valve-to-cylinder hose, m (paper Table 1: 3/16 in).
      hose_length: length of each of those hoses, m (paper Table 1: 0.8).
      dead_volume: oil volume of each chamber at its end of stroke (ports, cushions), m³ (estimate: 1.0e-6).
      cross_leakage: laminar leakage conductance across the piston, m³/(s·Pa) (estimate: 1.0e-15, i.e. about
        0.3 cm³/min at 5 MPa; Boaventura ICRA12 calls it negligible for this cylinder, the paper uncertain).
      moving_mass: piston, rod and rod-end mass moving with the stroke, kg (estimate: 0.1; the tendon armature).
    """

    piston_diameter: float = 1.6e-2
    rod_diameter: float = 1.0e-2
    stroke: float = 7.0e-2
    hose_diameter: float = 0.1875 * 0.0254
    hose_length: float = 0.8
    dead_volume: float = 1.0e-6
    cross_leakage: float = 1.0e-15
    moving_mass: float = 0.1

    def __post_init__(self) -> None:
        _validate.positive(self, "piston_diameter", "m")
        _validate.positive(self, "rod_diameter", "m")
        _validate.less_than(self, "rod_diameter", "piston_diameter")
        _validate.positive(self, "stroke", "m")
        _validate.non_negative(self, "hose_diameter", "m")
        _validate.non_negative(self, "hose_length", "m")
        _validate.positive(self, "dead_volume", "m³")
        _validate.non_negative(self, "cross_leakage", "m³/(s·Pa)")
        _validate.non_negative(self, "moving_mass", "kg")

    @property
    def piston_area(self) -> float:
        """A_1, the piston-side area, m² (Table 1: 2.01e-4)."""
        return 0.25 * math.pi * self.piston_diameter**2

    @property
    def ring_area(self) -> float:
        """A_2, the rod-side (annular) area, m² (Table 1: 1.23e-4)."""
        return 0.25 * math.pi * (self.piston_diameter**2 - self.rod_diameter**2)

    @property
    def hose_volume(self) -> float:
        """Oil volume of one valve-to-cylinder hose, m³."""
        return 0.25 * math.pi * self.hose_diameter**2 * self.hose_length

    def chamber_volumes(self, x: float) -> tuple[float, float]:
        """(V_A, V_B) in m³ at piston position ``x`` (m, 0 = retracted), hoses and dead volumes included."""
        return chamber_volumes(
            self.hose_volume + self.dead_volume, self.piston_area, self.ring_area, self.stroke, x
        )

    def force(self, p_a: float, p_b: float, p_ambient: float) -> float:
        """Hydraulic force of eq. 12, N, positive extending, from absolute pressures in Pa (see ``force``)."""
        return force(p_a, p_b, p_ambient, self.piston_area, self.ring_area)


@jit
def chamber_volumes(v0: float, a1: float, a2: float, stroke: float, x: float) -> tuple[float, float]:
    """(V_A, V_B), m³: ``v0`` (hose and dead volume, m³) plus the swept volumes at piston position ``x`` (m)."""
    return v0 + a1 * x, v0 + a2 * (stroke - x)


@jit
def force(p_a: float, p_b: float, p_ambient: float, a1: float, a2: float) -> float:
    """Hydraulic force of eq. 12, N, positive extending: ``(p_a - p_amb) A_1 - (p_b - p_amb) A_2``.

    Pressures are absolute, Pa; the ambient pressure acts on the rod's cross-section A_1 - A_2.
    """
    return (p_a - p_ambient) * a1 - (p_b - p_ambient) * a2
