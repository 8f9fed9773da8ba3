"""hyq_mj: the hydraulically actuated HyQ leg in MuJoCo, controlled as in Boaventura Cunha et al. (COBEM 2009)."""

from hyq_mj._gl import choose_backend

choose_backend()  # MuJoCo reads MUJOCO_GL when it is first imported: EGL when there is no display

from hyq_mj.hydraulics import (  # noqa: E402
    CylinderParams,
    FluidParams,
    FrictionParams,
    HydraulicParams,
    SupplyParams,
    ValveParams,
)
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator  # noqa: E402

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
