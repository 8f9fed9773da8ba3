"""Joint position control: the digital PID, the valve polarity and the overlap compensation in one policy."""

from __future__ import annotations

import numpy as np

from hyq_mj.control.deadband import InverseDeadband
from hyq_mj.control.pid import DigitalPID, PIDGains
from hyq_mj.simulator import CONTROL_TIMESTEP, Simulator


class PositionController:
    """``u = compensate(polarity · PID(q_ref - q))`` for both joints, at the 1 kHz control rate.

    Args:
      sim: the simulator whose valve overlaps and polarity are used.
      gains: PID gains, error in rad, output in normalised command.
      deadband_width: linear band of the overlap compensation; ``None`` turns the compensation off.
      limit: PID output bound, or ``None`` for the paper's plain form.
    """

    def __init__(
        self, sim: Simulator, gains: PIDGains, *, deadband_width: float | None = 0.005, limit: float | None = 1.0
    ) -> None:
        self.pid = DigitalPID(gains, CONTROL_TIMESTEP, limit=limit)
        self.compensate = None if deadband_width is None else InverseDeadband(sim.params.valve, width=deadband_width)
        self.polarity = sim.polarity

    def reset(self) -> None:
        """Forget the PID's integral and previous error."""
        self.pid.reset()

    def __call__(self, reference: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Valve commands (2,) for joint references and measured angles (2,), rad."""
        c = self.polarity * self.pid(np.asarray(reference) - np.asarray(q))
        return c if self.compensate is None else self.compensate(c)
