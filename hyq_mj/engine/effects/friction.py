"""Seal friction differing from the nominal: the static law's levels, and the LuGre dynamic law."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect, EffectError, Parameter

if TYPE_CHECKING:
    from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class Friction(Effect):
    """Extra seal friction on each cylinder, on top of the nominal ``FrictionParams``.

    The dry level follows the nominal Stribeck curve with the changed levels,
    ``F(v) = (F_C + ΔF_C) + ((F_S + ΔF_S) - (F_C + ΔF_C)) exp(-(v / (k v_s))²)`` (Armstrong-Hélouvry, Dupont and
    Canudas de Wit, Automatica 30 (1994) 1083), through MuJoCo's frictionloss as the nominal; the viscous part
    ``Δb`` adds to the tendon's damping. Negative changes (less friction than nominal) are allowed down to zero
    friction.
    """

    NAME: ClassVar[str] = "friction"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "coulomb": Parameter("N", -200.0, 2000.0, 20.0, 0.0, doc="change of the sliding (Coulomb) friction"),
        "static": Parameter("N", -300.0, 3000.0, 30.0, 0.0, doc="change of the breakaway (static) friction"),
        "stribeck_velocity": Parameter("1", 0.05, 20.0, 0.2, 1.0, fit=False,
                                       doc="Stribeck velocity as a multiple of the nominal"),
        "viscous": Parameter("N·s/m", -500.0, 20000.0, 200.0, 0.0, doc="change of the viscous friction"),
    }
    coulomb: tuple[float, float] = (0.0, 0.0)
    static: tuple[float, float] = (0.0, 0.0)
    stribeck_velocity: tuple[float, float] = (1.0, 1.0)
    viscous: tuple[float, float] = (0.0, 0.0)

    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        for j, nominal in enumerate(params.frictions):
            try:
                changed = dataclasses.replace(
                    nominal, coulomb=nominal.coulomb + self.coulomb[j], static=nominal.static + self.static[j],
                    stribeck_velocity=nominal.stribeck_velocity * self.stribeck_velocity[j],
                    viscous=nominal.viscous + self.viscous[j])
            except ValueError as error:
                raise EffectError(f"friction on the {('hip', 'knee')[j]}: {error}") from None
            params = params.with_joint(j, friction=changed)
        return params


@dataclasses.dataclass(frozen=True)
class LuGre(Effect):
    """The dry friction as the LuGre dynamic law instead of the static Stribeck level (``hydraulics.friction``).

    ``dz/dt = v - σ0 |v| z / g(v)``, ``F = σ0 z + σ1 dz/dt`` (Canudas de Wit et al., IEEE TAC 40 (1995) 419),
    ``g`` the Stribeck curve of the (possibly ``Friction``-changed) levels; integrated exactly per step in the
    kernel (``lugre_step``), its force acts with the pressures'. A joint with ``sigma0 = 0`` (the null) keeps the
    static law. Apply it explicitly through MuJoCo's step, so keep ``sigma1`` well below ``m_eff / dt`` (about
    1e5 N·s/m here).
    """

    NAME: ClassVar[str] = "lugre"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "sigma0": Parameter("N/m", 0.0, 1e8, 1e5, 0.0, doc="bristle stiffness (0: the static law)"),
        "sigma1": Parameter("N·s/m", 0.0, 2e4, 1e3, 0.0, doc="bristle damping"),
    }
    sigma0: tuple[float, float] = (0.0, 0.0)
    sigma1: tuple[float, float] = (0.0, 0.0)

    def pack(self, row: np.ndarray) -> None:
        for j in range(2):
            if self.sigma0[j] > 0.0:
                o = j * L.JOINT_PARAMS
                row[o + L.FRICTION_LAW] = 1.0
                row[o + L.LUGRE_SIGMA0] = self.sigma0[j]
                row[o + L.LUGRE_SIGMA1] = self.sigma1[j]
