"""All parameters of the leg's hydraulics in one frozen record, and its packing for the compiled kernel."""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.hydraulics import layout as L
from hyq_mj.hydraulics.cylinder import CylinderParams
from hyq_mj.hydraulics.fluid import FluidParams
from hyq_mj.hydraulics.friction import FrictionParams
from hyq_mj.hydraulics.supply import SupplyParams
from hyq_mj.hydraulics.valve import ValveParams


@dataclasses.dataclass(frozen=True)
class HydraulicParams:
    """The whole circuit: one supply shared by two identical valve-cylinder units (hip and knee).

    Defaults come from the paper's Table 1 and the datasheet; each field's docstring names its source. Use
    ``dataclasses.replace`` to change a part, e.g.
    ``replace(p, fluid=replace(p.fluid, bulk_modulus=1.6e9))``.
    """

    fluid: FluidParams = dataclasses.field(default_factory=FluidParams)
    supply: SupplyParams = dataclasses.field(default_factory=SupplyParams)
    valve: ValveParams = dataclasses.field(default_factory=ValveParams)
    cylinder: CylinderParams = dataclasses.field(default_factory=CylinderParams)
    friction: FrictionParams = dataclasses.field(default_factory=FrictionParams)

    def __post_init__(self) -> None:
        for name, kind in (
            ("fluid", FluidParams),
            ("supply", SupplyParams),
            ("valve", ValveParams),
            ("cylinder", CylinderParams),
            ("friction", FrictionParams),
        ):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"HydraulicParams.{name} must be a {kind.__name__}, got {getattr(self, name)!r}")
        if self.supply.cracking_pressure <= self.fluid.tank_pressure:
            raise ValueError(
                f"SupplyParams.cracking_pressure ({self.supply.cracking_pressure!r} Pa) must exceed "
                f"FluidParams.tank_pressure ({self.fluid.tank_pressure!r} Pa)"
            )

    def pack(self, *, closed_lengths: np.ndarray, substep: float) -> np.ndarray:
        """The flat parameter row of the kernel, shape (PARAM_SIZE,).

        Args:
          closed_lengths: pin-to-pin length of each cylinder at x = 0, shape (2,), m (from the MJCF tendon range).
          substep: the hydraulic integration step, s (the spool transition is exact for it).
        """
        row = np.zeros(L.PARAM_SIZE)
        phi, gamma = self.valve.spool_transition(substep)
        ov_pos, ov_neg = self.valve.overlaps
        v0 = self.cylinder.hose_volume + self.cylinder.dead_volume
        for j in range(2):
            o = j * L.JOINT_PARAMS
            row[o + L.KV] = self.valve.flow_coefficient
            row[o + L.LEAK] = self.valve.leakage_conductance
            row[o + L.DP_T] = self.valve.transition_pressure
            row[o + L.OV_POS] = ov_pos
            row[o + L.OV_NEG] = ov_neg
            row[o + L.PHI : o + L.PHI + 4] = phi.ravel()
            row[o + L.GAMMA : o + L.GAMMA + 2] = gamma
            row[o + L.AREA_A] = self.cylinder.piston_area
            row[o + L.AREA_B] = self.cylinder.ring_area
            row[o + L.V0] = v0
            row[o + L.STROKE] = self.cylinder.stroke
            row[o + L.CLOSED_LENGTH] = closed_lengths[j]
            row[o + L.CROSS_LEAK] = self.cylinder.cross_leakage
            row[o + L.F_COULOMB] = self.friction.coulomb
            row[o + L.F_STATIC] = self.friction.static
            row[o + L.V_STRIBECK] = self.friction.stribeck_velocity
        row[L.BETA] = self.fluid.bulk_modulus
        row[L.P_TANK] = self.fluid.tank_pressure
        row[L.P_VAPOUR] = self.fluid.vapour_pressure
        row[L.Q_PUMP] = self.supply.pump_flow
        row[L.P_CRACK] = self.supply.cracking_pressure
        row[L.K_RELIEF] = self.supply.override
        row[L.W_RELIEF] = self.supply.relief_transition
        row[L.V_SUPPLY] = self.supply.line_volume
        return row
