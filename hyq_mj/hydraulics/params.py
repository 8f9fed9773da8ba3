"""All parameters of the leg's hydraulics in one frozen record, shared by both joints or per joint."""

from __future__ import annotations

import dataclasses

from hyq_mj.hydraulics.cylinder import CylinderParams
from hyq_mj.hydraulics.fluid import FluidParams
from hyq_mj.hydraulics.friction import FrictionParams
from hyq_mj.hydraulics.supply import SupplyParams
from hyq_mj.hydraulics.valve import ValveParams

JOINT_NAMES = ("hip", "knee")


def _pair(value: object, name: str, kind: type) -> tuple:
    """``value`` as a (hip, knee) pair of ``kind`` records: one record is shared, a 2-sequence is per joint."""
    if isinstance(value, kind):
        return (value, value)
    if isinstance(value, (tuple, list)) and len(value) == 2 and all(isinstance(v, kind) for v in value):
        return tuple(value)
    raise TypeError(f"HydraulicParams.{name} must be a {kind.__name__} (both joints) or a (hip, knee) pair of them, "
                    f"got {value!r}")


@dataclasses.dataclass(frozen=True)
class HydraulicParams:
    """The whole circuit: one supply shared by two valve-cylinder units (hip and knee).

    ``valve``, ``cylinder`` and ``friction`` are one record shared by both joints (the default and the shorthand)
    or a ``(hip, knee)`` pair of records, so that a leak in the knee alone or a different overlap per valve can be
    expressed; ``valves``, ``cylinders`` and ``frictions`` always give the pair. Defaults come from the paper's
    Table 1 and the datasheet; each field's docstring names its source. Use ``dataclasses.replace`` or
    ``with_joint`` to change a part, e.g. ``replace(p, fluid=replace(p.fluid, bulk_modulus=1.6e9))``.
    """

    fluid: FluidParams = dataclasses.field(default_factory=FluidParams)
    supply: SupplyParams = dataclasses.field(default_factory=SupplyParams)
    valve: ValveParams | tuple[ValveParams, ValveParams] = dataclasses.field(default_factory=ValveParams)
    cylinder: CylinderParams | tuple[CylinderParams, CylinderParams] = dataclasses.field(
        default_factory=CylinderParams)
    friction: FrictionParams | tuple[FrictionParams, FrictionParams] = dataclasses.field(
        default_factory=FrictionParams)

    def __post_init__(self) -> None:
        for name, kind in (("fluid", FluidParams), ("supply", SupplyParams)):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"HydraulicParams.{name} must be a {kind.__name__}, got {getattr(self, name)!r}")
        for name, kind in (("valve", ValveParams), ("cylinder", CylinderParams), ("friction", FrictionParams)):
            pair = _pair(getattr(self, name), name, kind)
            # a pair of equal records is the shared form: store one, so equal parameters compare equal
            object.__setattr__(self, name, pair[0] if pair[0] == pair[1] else pair)
        if self.supply.cracking_pressure <= self.fluid.tank_pressure:
            raise ValueError(
                f"SupplyParams.cracking_pressure ({self.supply.cracking_pressure!r} Pa) must exceed "
                f"FluidParams.tank_pressure ({self.fluid.tank_pressure!r} Pa)"
            )

    @property
    def valves(self) -> tuple[ValveParams, ValveParams]:
        """(hip, knee) valve records."""
        return _pair(self.valve, "valve", ValveParams)

    @property
    def cylinders(self) -> tuple[CylinderParams, CylinderParams]:
        """(hip, knee) cylinder records."""
        return _pair(self.cylinder, "cylinder", CylinderParams)

    @property
    def frictions(self) -> tuple[FrictionParams, FrictionParams]:
        """(hip, knee) seal-friction records."""
        return _pair(self.friction, "friction", FrictionParams)

    @property
    def shared(self) -> bool:
        """Whether both joints have the same valve, cylinder and friction records."""
        return not any(isinstance(v, tuple) for v in (self.valve, self.cylinder, self.friction))

    def full_force(self, joint: int) -> float:
        """The largest extending force of ``joint``'s cylinder, N: the relief's cracking pressure on the piston
        against tank pressure, ``(P_Cr - P_T) A_1`` (3197 N with the defaults)."""
        return (self.supply.cracking_pressure - self.fluid.tank_pressure) * self.cylinders[joint].piston_area

    def with_joint(self, joint: int, *, valve: ValveParams | None = None, cylinder: CylinderParams | None = None,
                   friction: FrictionParams | None = None) -> "HydraulicParams":
        """A copy with joint ``joint``'s (0 hip, 1 knee) records replaced where given; the other joint keeps its."""
        if joint not in (0, 1):
            raise ValueError(f"joint must be 0 (hip) or 1 (knee), got {joint!r}")
        changes = {}
        for name, new, pair in (("valve", valve, self.valves), ("cylinder", cylinder, self.cylinders),
                                ("friction", friction, self.frictions)):
            if new is not None:
                items = list(pair)
                items[joint] = new
                changes[name] = tuple(items)
        return dataclasses.replace(self, **changes)
