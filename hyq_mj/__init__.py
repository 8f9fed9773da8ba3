"""hyq_mj: the hydraulically actuated HyQ leg in MuJoCo, controlled as in Boaventura Cunha et al. (COBEM 2009)."""

from hyq_mj.hydraulics import (
    CylinderParams,
    FluidParams,
    FrictionParams,
    HydraulicParams,
    SupplyParams,
    ValveParams,
)
from hyq_mj.simulator import CONTROL_TIMESTEP, Simulator

__all__ = [
    "CONTROL_TIMESTEP",
    "CylinderParams",
    "FluidParams",
    "FrictionParams",
    "HydraulicParams",
    "Simulator",
    "SupplyParams",
    "ValveParams",
]
__version__ = "0.1.0"
