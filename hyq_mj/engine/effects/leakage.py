"""Leakage the nominal model lacks: across the piston, and from a chamber to tank."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect, Parameter

if TYPE_CHECKING:
    from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class InternalLeakage(Effect):
    """Extra laminar leakage across the piston of each cylinder, ``q_AB = G (p_A - p_B)`` (Merritt, Hydraulic
    Control Systems (1967) §5.2, C_ip), added to ``CylinderParams.cross_leakage``; implicit in the kernel."""

    NAME: ClassVar[str] = "internal_leakage"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "conductance": Parameter("m³/(s·Pa)", 0.0, 5e-11, 2e-13, 0.0, doc="extra cross-piston conductance"),
    }
    conductance: tuple[float, float] = (0.0, 0.0)

    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        for j, nominal in enumerate(params.cylinders):
            params = params.with_joint(j, cylinder=dataclasses.replace(
                nominal, cross_leakage=nominal.cross_leakage + self.conductance[j]))
        return params


@dataclasses.dataclass(frozen=True)
class ExternalLeakage(Effect):
    """Laminar leakage from each chamber to tank (a worn rod seal, a bleed), ``q = -G (p - p_T)`` (Merritt §5.2,
    C_ep), per chamber ``[joint][A, B]``; implicit in the kernel like the valve's own leakage."""

    NAME: ClassVar[str] = "external_leakage"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "conductance": Parameter("m³/(s·Pa)", 0.0, 5e-11, 2e-13, 0.0, shape="chamber",
                                 doc="conductance chamber -> tank"),
    }
    conductance: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))

    def pack(self, row: np.ndarray) -> None:
        for j in range(2):
            o = j * L.JOINT_PARAMS
            row[o + L.EXT_LEAK_A] += self.conductance[j][0]
            row[o + L.EXT_LEAK_B] += self.conductance[j][1]


@dataclasses.dataclass(frozen=True)
class TurbulentLeakage(Effect):
    """Leakage from each chamber to tank through a short gap that flows turbulently,
    ``q = -k sqrt(2 |p - p_T|) sign(p - p_T)`` (the orifice law of eq. 8-9, laminar near zero drop), per chamber:
    a leak of another shape than ``ExternalLeakage``'s laminar one, which the blind benchmark hides behind it."""

    NAME: ClassVar[str] = "turbulent_leakage"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "coefficient": Parameter("m³/(s·Pa^0.5)", 0.0, 1e-7, 2e-10, 0.0, shape="chamber",
                                 doc="orifice coefficient chamber -> tank"),
    }
    coefficient: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))

    def pack(self, row: np.ndarray) -> None:
        for j in range(2):
            o = j * L.JOINT_PARAMS
            row[o + L.EXT_ORIFICE_A] += self.coefficient[j][0]
            row[o + L.EXT_ORIFICE_B] += self.coefficient[j][1]
