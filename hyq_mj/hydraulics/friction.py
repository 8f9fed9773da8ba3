"""Cylinder seal friction: viscous, Coulomb and stiction (Stribeck) terms."""

from __future__ import annotations

import dataclasses
import math

from hyq_mj import _validate
from hyq_mj._jit import jit


@dataclasses.dataclass(frozen=True)
class FrictionParams:
    """Seal friction of one cylinder, along its axis, SI units.

    The viscous part is the cylinder tendon's damping in MuJoCo (integrated implicitly). The dry part is MuJoCo's
    tendon friction loss, a constraint that truly sticks: a cylinder loaded below the breakaway force does not move.
    Its level follows a Stribeck curve of the piston speed, set by hyq_mj every step; MuJoCo builds the constraint at
    the start of a step, so a level acts 2 ms after the speed it was computed from.

    Attributes:
      viscous: N·s/m (paper Table 1: 500).
      coulomb: dry friction while sliding, N (estimate: 50, datasheet 40-60 N).
      static: breakaway force, N (estimate: 75, 1.5 × Coulomb).
      stribeck_velocity: speed in m/s over which the dry friction falls from ``static`` to ``coulomb``
        (estimate: 0.01).
    """

    viscous: float = 500.0
    coulomb: float = 50.0
    static: float = 75.0
    stribeck_velocity: float = 0.01

    def __post_init__(self) -> None:
        _validate.non_negative(self, "viscous", "N·s/m")
        _validate.non_negative(self, "coulomb", "N")
        _validate.non_negative(self, "static", "N")
        _validate.positive(self, "stribeck_velocity", "m/s")
        if self.static < self.coulomb:
            raise ValueError(
                f"FrictionParams.static ({self.static!r} N) must be at least FrictionParams.coulomb "
                f"({self.coulomb!r} N): the breakaway force cannot be below the sliding friction"
            )


@jit
def dry_friction_level(v: float, coulomb: float, static: float, stribeck_velocity: float) -> float:
    """Magnitude of the dry friction force in N at piston speed ``v`` (m/s): the Stribeck curve.

    ``F_C + (F_S - F_C) · exp(-(v / v_s)²)``.
    """
    r = v / stribeck_velocity
    return coulomb + (static - coulomb) * math.exp(-r * r)


@jit
def lugre_step(z: float, v: float, dt: float, sigma0: float, sigma1: float, coulomb: float, static: float,
               stribeck_velocity: float) -> tuple[float, float]:
    """One step of the LuGre dynamic friction law at a piston speed ``v`` (m/s) held over ``dt`` (s).

    Canudas de Wit, Olsson, Åström and Lischinsky, IEEE TAC 40 (1995) 419:
    ``dz/dt = v - σ0 |v| z / g(v)``, ``F = σ0 z + σ1 dz/dt`` with ``g(v)`` the Stribeck curve of
    ``dry_friction_level`` (the viscous term σ2 v is the seal's viscous friction, integrated by MuJoCo). For ``v``
    held over the step the bristle equation is linear in ``z`` and is integrated exactly,
    ``z1 = z0 e^(-a dt) + v (1 - e^(-a dt)) / a`` with ``a = σ0 |v| / g(v)``, so it is stable at any step; ``dz/dt``
    is the step's mean rate ``(z1 - z0) / dt``.

    Args:
      z: bristle deflection at the start of the step, m.
      sigma0: bristle stiffness, N/m; sigma1: bristle damping, N·s/m; coulomb, static: N; stribeck_velocity: m/s.

    Returns:
      ``(z1, F)``: the deflection at the end of the step (m) and the friction force over it (N), positive in the
      direction of ``v`` (it opposes the motion).
    """
    g = dry_friction_level(abs(v), coulomb, static, stribeck_velocity)
    a = sigma0 * abs(v) / g
    ad = a * dt
    if ad > 1e-12:
        decay = math.exp(-ad)
        z1 = z * decay + v * (-math.expm1(-ad)) / a
    else:
        z1 = z + v * dt
    return z1, sigma0 * z1 + sigma1 * (z1 - z) / dt
