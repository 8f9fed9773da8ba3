"""The oil's compliance differing from the nominal: a changed bulk modulus, or entrained air."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect, EffectError, Parameter

if TYPE_CHECKING:
    from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class BulkModulus(Effect):
    """The effective bulk modulus as a multiple of the nominal ``FluidParams.bulk_modulus`` (chambers and supply
    line; hoses stiffer or softer than identified)."""

    NAME: ClassVar[str] = "bulk_modulus"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "factor": Parameter("1", 0.05, 8.0, 0.05, 1.0, shape="shared", doc="β_eff over its nominal"),
    }
    factor: float = 1.0

    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        try:
            fluid = dataclasses.replace(params.fluid, bulk_modulus=params.fluid.bulk_modulus * self.factor)
        except ValueError as error:
            raise EffectError(f"bulk_modulus: {error}") from None
        return dataclasses.replace(params, fluid=fluid)


@dataclasses.dataclass(frozen=True)
class EntrainedAir(Effect):
    """Undissolved air in the chambers of each cylinder: the pressure-dependent bulk modulus of
    ``hydraulics.fluid.entrained_air_bulk_modulus`` (Yu, Chen and Lu 1994), with the air's volume ``fraction`` at
    tank pressure and its polytropic ``index``. Soft at low pressure, nearly the oil's at high pressure."""

    NAME: ClassVar[str] = "entrained_air"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "fraction": Parameter("1", 0.0, 0.2, 0.002, 0.0, doc="air volume fraction at tank pressure"),
        "index": Parameter("1", 1.0, 1.4, 0.1, 1.4, shape="shared", fit=False,
                           doc="polytropic index (1 isothermal, 1.4 adiabatic)"),
    }
    fraction: tuple[float, float] = (0.0, 0.0)
    index: float = 1.4

    def pack(self, row: np.ndarray) -> None:
        for j in range(2):
            if self.fraction[j] > 0.0:
                o = j * L.JOINT_PARAMS
                row[o + L.AIR_FRACTION] = self.fraction[j]
                row[o + L.AIR_INDEX] = self.index


@dataclasses.dataclass(frozen=True)
class AirRelease(Effect):
    """Air that is free at low pressure and dissolves above a saturation pressure
    (``hydraulics.fluid.released_air_bulk_modulus``): a compliance of another shape than ``EntrainedAir``'s, which
    the blind benchmark hides behind that candidate. Not combinable with ``EntrainedAir`` in one row."""

    NAME: ClassVar[str] = "air_release"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "fraction": Parameter("1", 0.0, 0.2, 0.002, 0.0, doc="free air volume fraction at tank pressure"),
        "saturation": Parameter("Pa", 2e5, 1e7, 1e5, 5e5, shape="shared", fit=False,
                                doc="pressure above which the air has dissolved, absolute"),
        "index": Parameter("1", 1.0, 1.4, 0.1, 1.0, shape="shared", fit=False, doc="polytropic index"),
    }
    fraction: tuple[float, float] = (0.0, 0.0)
    saturation: float = 5e5
    index: float = 1.0

    def pack(self, row: np.ndarray) -> None:
        for j in range(2):
            if self.fraction[j] > 0.0:
                o = j * L.JOINT_PARAMS
                if row[o + L.AIR_FRACTION] > 0.0:
                    raise EffectError("air_release and entrained_air both set the air of one joint: give one")
                row[o + L.AIR_FRACTION] = self.fraction[j]
                row[o + L.AIR_INDEX] = self.index
                row[o + L.AIR_SATURATION] = self.saturation
