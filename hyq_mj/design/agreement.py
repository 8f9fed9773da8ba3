"""The linear model against the non-linear simulator: open-loop command steps about an operating point, and the
closed-loop sine tracking of the paper's Fig. 8 on both.

A command step starts from the leg at rest at ``q0`` with the spool brought slowly to the edge of its overlap (the
valve closed, no flow), then opens the valve by ``opening`` (a fraction of the nominal opening, the compensated
command of the linear model) and holds it. The linear model is ``hyq_mj.design.linear.state_space`` at the leg's state
just before the step, with the flow gains of the metering edges that the step opens (``direction``), and the hip-knee
coupling; both are compared on the stepped joint's angle change.
"""

from __future__ import annotations

import dataclasses
import math
import control
import numpy as np

from hyq_mj import _validate
from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.pid import DigitalPID, PIDGains
from hyq_mj.engine import rollout
from hyq_mj.experiments.tracking import SINE_CENTRE, sine_tracking
from hyq_mj.experiments.gait import JOINT_RANGE
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.experiments.metrics import nrmse
from hyq_mj.design.linear import STATE_NAMES, OperatingPoint, operating_point, state_space
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.design.tuning import pid_transfer_function

APPROACH = 0.3  # s: the spool is ramped to the overlap edge over 60 % of this, then held


@dataclasses.dataclass(frozen=True)
class StepComparison:
    """One open-loop command step on both models. SI units.

    Attributes:
      q0: (2,) joint angles just before the step, rad.
      joint: the stepped joint (0 hip, 1 knee).
      opening: the step in compensated command (normalised valve opening, signed).
      time: (T,) s after the step.
      nonlinear: (T,) angle change of the stepped joint in the simulator, rad.
      linear: (T,) the same in the linear model, rad.
    """

    q0: np.ndarray
    joint: int
    opening: float
    time: np.ndarray
    nonlinear: np.ndarray
    linear: np.ndarray

    @property
    def nrmse(self) -> float:
        """RMS of linear minus non-linear over the range of the non-linear response (a fraction)."""
        return nrmse(self.linear, self.nonlinear)


def command_step(q0: np.ndarray, joint: int, opening: float, *, duration: float = 1.0,
                 params: HydraulicParams | None = None) -> StepComparison:
    """Step the valve of ``joint`` open by ``opening`` (0 < |opening| <= 1) at the leg resting at ``q0`` (rad), for
    ``duration`` s, on the simulator and on the linear model."""
    if joint not in (0, 1):
        raise ValueError(f"joint must be 0 (hip) or 1 (knee), got {joint!r}")
    if not (_validate.number(opening) and 0 < abs(opening) <= 1):
        raise ValueError(f"opening must be a number with 0 < |opening| <= 1 (normalised), got {opening!r}")
    if not (_validate.number(duration) and 10 * CONTROL_TIMESTEP <= duration <= 600.0):
        raise ValueError(f"duration must be a number of seconds from 0.01 to 600, got {duration!r}")
    opening, duration = float(opening), float(duration)
    sim = Simulator("fixed", params)
    sim.reset(q0)
    positive, negative = sim.params.valves[joint].overlaps
    edge = positive if opening > 0 else -negative
    n_approach = int(round(APPROACH / CONTROL_TIMESTEP))
    n = int(round(duration / CONTROL_TIMESTEP))
    u = np.zeros((n_approach + n, 2))
    # bring the spool to the edge of the overlap without overshooting it, then open it
    u[:n_approach, joint] = edge * (1.0 - 1e-5) * np.minimum(1.0, (np.arange(n_approach) + 1) / (0.6 * n_approach))
    u[n_approach:, joint] = edge + np.sign(opening) * (1.0 - abs(edge)) * abs(opening)
    traj = rollout.rollout(u, engine=sim.engine, reset=False)
    at_edge = n_approach - 1
    start = traj.q[0, at_edge]
    nonlinear = traj.q[0, n_approach:, joint] - start[joint]
    # the linear model about the middle of the step: the leg passing ``start`` with the valve open by half the
    # step; the step starts from the rest state's deviation from that point and adds the other half
    half = np.zeros(2)
    half[joint] = 0.5 * opening
    op = operating_point(start, opening=tuple(half), params=params)
    x0 = np.zeros(len(STATE_NAMES))
    x0[2 * joint] = -half[joint]
    x0[4:8] = (traj.pressures[0, at_edge] - op.pressures).ravel()
    speed = op.piston_velocity / op.lever_arm  # rad/s of the operating point
    x0[10:12] = traj.dq[0, at_edge] - speed
    time = (np.arange(n) + 1) * CONTROL_TIMESTEP
    t = np.concatenate([[0.0], time])
    inputs = np.zeros((2, n + 1))
    inputs[joint] = half[joint]
    response = control.forced_response(state_space(op, params=params), T=t, U=inputs, X0=x0)
    linear = (speed[joint] * t + response.outputs[joint])[1:]
    return StepComparison(start, joint, float(opening), time, nonlinear, linear)


def step_opening(q0: np.ndarray, joint: int, travel: float, *, duration: float = 1.0,
                 params: HydraulicParams | None = None) -> float:
    """The opening whose step moves ``joint`` by ``travel`` rad (> 0) in ``duration`` s on the linear model, signed
    towards the farther end of the joint's range.

    Raises:
      ValueError: for a bad joint or travel, or a travel that needs more than the fully open valve.
    """
    if joint not in (0, 1):
        raise ValueError(f"joint must be 0 (hip) or 1 (knee), got {joint!r}")
    if not (_validate.number(travel) and 0 < travel < math.pi):
        raise ValueError(f"travel must be a number of radians in (0, π), got {travel!r}")
    if not (_validate.number(duration) and 10 * CONTROL_TIMESTEP <= duration <= 600.0):
        raise ValueError(f"duration must be a number of seconds from 0.01 to 600, got {duration!r}")
    room = JOINT_RANGE[joint] - np.asarray(q0)[joint]  # (down, up), rad
    angle_sign = 1.0 if abs(room[1]) >= abs(room[0]) else -1.0
    sign = 1 if angle_sign * np.sign(operating_point(q0, params=params).lever_arm[joint]) > 0 else -1
    op = operating_point(q0, direction=sign, params=params)
    t = np.arange(int(round(duration / CONTROL_TIMESTEP)) + 1) * CONTROL_TIMESTEP
    u = np.zeros((2, len(t)))
    u[joint] = sign
    travel_per_opening = abs(control.forced_response(state_space(op, params=params), T=t, U=u).outputs[joint][-1])
    opening = travel / travel_per_opening
    if opening > 1.0:
        raise ValueError(f"a travel of {travel!r} rad in {duration!r} s needs the valve {opening:.2f} times fully open")
    return float(sign * opening)


@dataclasses.dataclass(frozen=True)
class SineComparison:
    """Closed-loop sine tracking with the same PID on the linear model and on the simulator (Fig. 8). SI units.

    Attributes:
      time: (T,) s.
      reference: (T, 2) rad.
      nonlinear: (T, 2) joint angles in the simulator, rad.
      linear: (T, 2) joint angles in the linear model (operating point plus deviation), rad.
      stable: whether the linear closed loop is stable (its eigenvalues inside the unit circle).
    """

    time: np.ndarray
    reference: np.ndarray
    nonlinear: np.ndarray
    linear: np.ndarray
    stable: bool


def linear_tracking(op: OperatingPoint, gains: PIDGains, reference: np.ndarray, *,
                    params: HydraulicParams | None = None) -> tuple[np.ndarray, bool]:
    """Track ``reference`` ((T + 1, 2) rad, one sample per control step from t = 0) with the digital PID
    (``DigitalPID``, as on the simulator) on the linear model about ``op``, under a zero-order hold.

    Returns ``(q, stable)``: (T, 2) angles after each step, rad (operating point plus deviation, starting at rest
    at the operating point), and whether the linear closed loop is stable.
    """
    sysd = control.c2d(state_space(op, params=params), CONTROL_TIMESTEP, "zoh")
    a, b, c = np.asarray(sysd.A), np.asarray(sysd.B), np.asarray(sysd.C)
    pid_ = DigitalPID(gains, CONTROL_TIMESTEP)
    polarity = np.sign(op.lever_arm)
    refs = np.asarray(reference, dtype=float) - op.q
    x = np.zeros(a.shape[0])
    q = np.empty((len(refs) - 1, 2))
    for k in range(len(refs) - 1):
        x = a @ x + b @ (polarity * pid_(refs[k] - c @ x))
        q[k] = op.q + c @ x
    loop = control.feedback(sysd * _pid_mimo(gains, polarity), np.eye(2))
    return q, bool(np.max(np.abs(loop.poles())) < 1.0)


def sine_comparison(*, gains: PIDGains | None = None, duration: float = 4.0) -> SineComparison:
    """The sine of ``hyq_mj.experiments.tracking.sine_tracking`` (±10° at 0.5 Hz about PID 2's point) under the same PID on
    the simulator and on the linear model about that point, valve closed (the paper's linear model)."""
    gains = scaled_table()[CLASSIC] if gains is None else gains
    run = sine_tracking(duration=duration, gains=gains)
    refs = np.concatenate([SINE_CENTRE[None, :], run.reference])
    q, stable = linear_tracking(operating_point(SINE_CENTRE), gains, refs)
    return SineComparison(run.time, run.reference, run.q, q, stable)


def _pid_mimo(gains: PIDGains, polarity: np.ndarray) -> control.StateSpace:
    """The two digital PIDs (eq. 17-19) with the valve polarity, side by side (discrete)."""
    return control.append(*(control.ss(polarity[j] * pid_transfer_function(gains.kp[j], gains.ki[j], gains.kd[j], CONTROL_TIMESTEP))
                            for j in range(2)))
