"""The paper's experiment (§4-5): the fixed leg tracks the walking cycle under the classic PID and under gain
scheduling, and a sine under the classic PID (the simulated part of Fig. 8)."""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.leg.conventions import model_from_paper
from hyq_mj.engine import rollout
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.experiments.metrics import Criteria, criteria
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.experiments.gait import CycloidGait

CONTROLLERS = ("pid", "gain_scheduled")
JOINTS = ("hip", "knee")


@dataclasses.dataclass(frozen=True)
class Run:
    """A recorded closed-loop run, one sample after every 1 ms step. SI units, model convention.

    Attributes:
      controller: ``"pid"``, ``"gain_scheduled"`` or ``"sine"``.
      time: (T,) s.
      reference: (T, 2) joint references at ``time``, rad.
      q: (T, 2) joint angles, rad.
      command: (T, 2) valve commands applied during the step that ended at ``time``, normalised (× 10 V).
      pressures: (T, 2, 2) chamber pressures [joint, A/B], Pa absolute.
      supply_pressure: (T,) Pa absolute.
      qpos: (T, nq) the whole MuJoCo position (for replaying and rendering).
      force: (T, 2) hydraulic force of each cylinder, N, positive extending.
      workspace: (T, 2) workspace of each joint (0 = PID 1 ... 2 = PID 3), or None without scheduling.
      period: the length of the window the metrics cover (the last period of the run), s.
      metrics: per joint, the criteria over that window.
      switches: (2, 2) gain switches [joint, border] within that window (zeros without scheduling).
    """

    controller: str
    time: np.ndarray
    reference: np.ndarray
    q: np.ndarray
    command: np.ndarray
    pressures: np.ndarray
    supply_pressure: np.ndarray
    qpos: np.ndarray
    force: np.ndarray
    workspace: np.ndarray | None
    period: float
    metrics: dict[str, Criteria]
    switches: np.ndarray

    @property
    def error(self) -> np.ndarray:
        """(T, 2) tracking error, reference minus angle, rad."""
        return self.reference - self.q


def closed_loop(
    sim: Simulator,
    controller: PositionController,
    reference: Callable[[np.ndarray], np.ndarray],
    duration: float,
    *,
    window: float,
    name: str,
    progress: Callable[[int], None] | None = None,
) -> Run:
    """Track ``reference(t) -> (..., 2)`` rad for ``duration`` s from rest on its start; metrics over the last
    ``window`` s. ``progress(n)`` is called with the number of steps done, every 100 steps."""
    if not (np.isfinite(duration) and duration > 0 and np.isfinite(window) and 0 < window <= duration + 1e-12):
        raise ValueError(f"need 0 < window <= duration (s), got window {window!r} and duration {duration!r}")
    n = int(round(duration / CONTROL_TIMESTEP))
    time = (np.arange(n) + 1) * CONTROL_TIMESTEP
    refs = reference(np.concatenate([[0.0], time]))
    sim.reset(refs[0])
    q0 = sim.q
    controller.reset(refs[0])
    scheduler = controller.scheduler
    ws = np.empty((n, 2), dtype=int) if scheduler is not None else None
    start = n - int(round(window / CONTROL_TIMESTEP))
    counted = np.zeros((2, 2), dtype=int)

    def policy(k: int, measured: Trajectory) -> np.ndarray:
        nonlocal counted
        if k == start and scheduler is not None:
            counted = scheduler.switches.copy()
        u = controller(refs[k], measured.q[0, -1])
        if ws is not None:
            ws[k] = scheduler.current
        return u

    traj = rollout.closed_loop(policy, n, engine=sim.engine, reset=False, progress=progress)
    q, u, p, ps = traj.q[0], traj.command[0], traj.pressures[0], traj.supply_pressure[0]
    qpos, force = traj.qpos[0], traj.hydraulic_force[0]
    # the window covers one period exactly: from the sample at its start (the initial state when it is the whole run)
    t_all = np.concatenate([[0.0], time])
    e_all = np.concatenate([refs[:1] - q0, refs[1:] - q])
    metrics = {joint: criteria(t_all[start:], e_all[start:, j]) for j, joint in enumerate(JOINTS)}
    switches = scheduler.switches - counted if scheduler is not None else np.zeros((2, 2), dtype=int)
    return Run(name, time, refs[1:], q, u, p, ps, qpos, force, ws, window, metrics, switches)


def walking(
    controller: str,
    *,
    gait: CycloidGait = CycloidGait(),
    cycles: int = 2,
    scene: str = "fixed",
    pid_gains: PIDGains | None = None,
    workspaces: Workspaces | None = None,
    progress: Callable[[int], None] | None = None,
) -> Run:
    """The walking experiment for ``controller`` in ``CONTROLLERS``: ``cycles`` periods, metrics over the last.

    Defaults are the paper's: the classic PID uses PID 2 of Table 2, gain scheduling the three rows, all times the
    scale factors 0.30 (hip) and 0.80 (knee), read as V/rad on the ±10 V valve input.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    if not (isinstance(cycles, int) and cycles >= 1):
        raise ValueError(f"cycles must be a whole number >= 1, got {cycles!r}")
    sim = Simulator(scene)
    if controller == "pid":
        gains: PIDGains | Workspaces = scaled_table()[CLASSIC] if pid_gains is None else pid_gains
    else:
        gains = Workspaces.paper() if workspaces is None else workspaces
    policy = PositionController(sim, gains)
    return closed_loop(sim, policy, gait.joint_angles, cycles * gait.period, window=gait.period, name=controller,
                       progress=progress)


SINE_CENTRE = model_from_paper(np.radians([64.0, 64.0]))  # rad: PID 2's operating point
SINE_CENTRE.flags.writeable = False
SINE_AMPLITUDE = np.radians(10.0)  # rad
SINE_FREQUENCY = 0.5  # Hz


def sine_tracking(*, duration: float = 4.0, gains: PIDGains | None = None, scene: str = "fixed") -> Run:
    """±10° sines at 0.5 Hz about PID 2's operating point on both joints (knee in antiphase), under the classic PID:
    the simulated part of the paper's Fig. 8. Metrics over the last period."""
    sim = Simulator(scene)
    policy = PositionController(sim, scaled_table()[CLASSIC] if gains is None else gains)

    def reference(t: np.ndarray) -> np.ndarray:
        s = SINE_AMPLITUDE * np.sin(2 * np.pi * SINE_FREQUENCY * np.asarray(t))[..., None]
        return SINE_CENTRE + s * np.array([1.0, -1.0])

    return closed_loop(sim, policy, reference, duration, window=1.0 / SINE_FREQUENCY, name="sine")
