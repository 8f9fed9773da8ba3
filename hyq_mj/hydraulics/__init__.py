"""The hydraulic circuit of the paper's §3: one module per component, the compiled step in ``kernel``."""

from hyq_mj.hydraulics.cylinder import CylinderParams
from hyq_mj.hydraulics.fluid import FluidParams
from hyq_mj.hydraulics.friction import FrictionParams
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.hydraulics.supply import SupplyParams
from hyq_mj.hydraulics.valve import ValveParams

__all__ = ["CylinderParams", "FluidParams", "FrictionParams", "HydraulicParams", "SupplyParams", "ValveParams"]
