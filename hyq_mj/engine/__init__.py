"""The batched engine: N simulations, each a row with its own parameters and effects, one compiled step."""

from hyq_mj.engine.blowup import BlowUpError
from hyq_mj.engine.engine import CONTROL_TIMESTEP, Engine
from hyq_mj.engine.trajectory import Trajectory

__all__ = ["BlowUpError", "CONTROL_TIMESTEP", "Engine", "Trajectory"]
