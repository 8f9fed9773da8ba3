"""Joint position control: the digital PID, optional gain scheduling, the valve polarity and the overlap
compensation in one policy."""

from __future__ import annotations

import numpy as np

from hyq_mj.control.deadband import InverseDeadband
from hyq_mj.control.pid import DigitalPID, PIDGains
from hyq_mj.control.scheduling import GainScheduler, Workspaces
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator


class PositionController:
    """``u = compensate(polarity · PID(q_ref - q))`` for both joints, at the 1 kHz control rate.

    Args:
      sim: the simulator whose valve overlaps and polarity are used.
      gains: fixed PID gains (error in rad, output in normalised command), or ``Workspaces`` for gain scheduling
        (on the variable ``schedule_on`` names, with the gain change ``transfer`` names).
      deadband_width: band of the overlap compensation; ``None`` turns the compensation off.
      limit: PID output bound with anti-windup, or ``None`` for the paper's plain form.
      schedule_on: ``"reference"`` (the position within the walking cycle, the default) or ``"measured"`` (the
        joint angles): the variable that picks the workspace.
      transfer: how the gains change at a switch (``DigitalPID.retune``): ``"ramp"`` over ``ramp_time``,
        ``"bumpless"`` or ``"step"``.
      ramp_time: s.
      sample_time: the control period, s (1 ms in the paper; a multiple of it in coarser environments).
    """

    def __init__(
        self,
        sim: Simulator,
        gains: PIDGains | Workspaces,
        *,
        deadband_width: float | None = 0.005,
        limit: float | None = 1.0,
        schedule_on: str = "reference",
        transfer: str = "ramp",
        ramp_time: float = 0.05,
        sample_time: float = CONTROL_TIMESTEP,
    ) -> None:
        if schedule_on not in ("reference", "measured"):
            raise ValueError(f"schedule_on must be 'reference' or 'measured', got {schedule_on!r}")
        if transfer not in ("ramp", "bumpless", "step"):
            raise ValueError(f"transfer must be 'ramp', 'bumpless' or 'step', got {transfer!r}")
        if not (isinstance(ramp_time, (int, float)) and np.isfinite(ramp_time) and ramp_time >= 0):
            raise ValueError(f"ramp_time must be a finite number >= 0 s, got {ramp_time!r}")
        self.schedule_on = schedule_on
        self.transfer = transfer
        self.ramp_samples = max(1, int(round(ramp_time / sample_time))) if sample_time > 0 else 1
        self.scheduler = GainScheduler(gains) if isinstance(gains, Workspaces) else None
        if self.scheduler is None and not isinstance(gains, PIDGains):
            raise TypeError(f"gains must be PIDGains or Workspaces, got {type(gains).__name__}")
        first = gains if self.scheduler is None else gains.gains[1]
        self.pid = DigitalPID(first, sample_time, limit=limit)
        self.compensate = None if deadband_width is None else InverseDeadband(sim.params.valves, width=deadband_width)
        self.polarity = sim.polarity

    def reset(self, q: np.ndarray | None = None) -> None:
        """Forget the PID's integral and previous error; with a scheduler, start in the workspaces of ``q`` (rad,
        the reference or the measured angles, as ``schedule_on`` says)."""
        self.pid.reset()
        if self.scheduler is not None:
            self.scheduler.current = None
            if q is not None:
                self.scheduler.reset(q)
                self.pid.retune(self.scheduler.gains(), transfer="step")

    def __call__(self, reference: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Valve commands (2,) for joint references and measured angles (2,), rad."""
        if self.scheduler is not None:
            if self.scheduler.update(reference if self.schedule_on == "reference" else q):
                self.pid.retune(self.scheduler.gains(), transfer=self.transfer, ramp_samples=self.ramp_samples)
        c = self.polarity * self.pid(np.asarray(reference) - np.asarray(q))
        return c if self.compensate is None else self.compensate(c)
