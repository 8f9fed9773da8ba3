"""The paper's design path (§4.1) at Table 2's three operating points: the plants a PID is tuned on, and the tuning.

Where the valve is linearised. A closed, overlapped valve has no flow-pressure coefficient K_c, and the hip's oil
column is then damped only by the seal's viscous friction (ζ ≈ 0.03 at 12-13 Hz). No PID meets the specification on
that plant (``tests/test_tuning.py`` shows the search failing). The walking cycle crosses each operating point at
speed, with the valve open; there K_c of eq. 8-9 adds damping. So each joint is tuned at the opening the walk needs
there, in both directions (extending and retracting, whose flow gains differ with the asymmetric cylinder), at the
RMS reference speed over the samples of the walk nearest that point. The gains are then checked on the closed
valve too, and the README reports what happens there.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import scipy.optimize

from hyq_mj import _validate
from hyq_mj.control.paper import OPERATING_POINTS
from hyq_mj.leg.conventions import model_from_paper
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.design.linear import operating_point, siso
from hyq_mj.experiments.gait import CycloidGait
from hyq_mj.design.tuning import Specification, StepMetrics, Tuning, discretise, step_metrics, tune

POINTS = tuple(model_from_paper(p) for p in OPERATING_POINTS)  # rad, model convention


def walking_speeds(gait: CycloidGait = CycloidGait(), points: tuple[np.ndarray, ...] = POINTS) -> np.ndarray:
    """(P, 2) RMS reference speed (rad/s) per joint over the walk's samples whose hip angle is nearest each point
    (the workspaces of gain scheduling, whose borders lie halfway between the points).

    The RMS, the measure valves are sized by, rather than the mean |speed|: at PID 3 the hip's mean speed (0.91
    rad/s against an RMS of 1.24 on the fitted gait) opens the valve too little for any PID to settle within 0.5 s
    (the search's best settles in 0.504 s)."""
    t = np.linspace(0.0, gait.period, 2001)[:-1]
    q = gait.joint_angles(t)
    dq = np.gradient(gait.joint_angles(np.concatenate([t, [gait.period]])), axis=0)[:-1] / (t[1] - t[0])
    nearest = np.argmin(np.abs(q[:, :1] - np.array([p[0] for p in points])[None, :]), axis=1)
    return np.array([np.sqrt(np.mean(dq[nearest == i] ** 2, axis=0)) for i in range(len(points))])


@dataclasses.dataclass(frozen=True)
class DesignPlants:
    """The plants of one joint at one point: angle over PID output (valve polarity included), continuous.

    Attributes:
      openings: (extending, retracting) compensated openings that move the joint at the design speed, signed.
      flowing: the two plants linearised at those openings.
      closed: the plant with the valve closed (leg at rest, flow gains of both directions averaged).
    """

    openings: tuple[float, float]
    flowing: tuple[control.TransferFunction, control.TransferFunction]
    closed: control.TransferFunction


def design_plants(q: np.ndarray, joint: int, speed: float, *, params: HydraulicParams | None = None) -> DesignPlants:
    """Plants of ``joint`` at ``q`` (rad) for a joint speed ``speed`` (rad/s, > 0) through it, either way.

    Each direction's opening is the one at which the flowing operating point (``operating_point(q, opening=c0)``)
    moves the joint at ``speed``.

    Raises:
      ValueError: for a joint other than 0 or 1, a speed that is not a finite number > 0 rad/s, or a speed the valve
        cannot reach fully open.
    """
    if joint not in (0, 1):
        raise ValueError(f"joint must be 0 (hip) or 1 (knee), got {joint!r}")
    if not (_validate.number(speed) and speed > 0):
        raise ValueError(f"speed must be a finite number > 0 rad/s, got {speed!r}")
    rest = operating_point(q, params=params)
    polarity = float(np.sign(rest.lever_arm[joint]))

    def flowing(c0: float):
        opening = np.zeros(2)
        opening[joint] = c0
        return operating_point(q, opening=tuple(opening), params=params)

    def excess(c0: float) -> float:  # joint speed at opening c0 beyond the target, rad/s
        op = flowing(c0)
        return abs(op.piston_velocity[joint] / op.lever_arm[joint]) - speed

    openings, plants = [], []
    for sign in (1.0, -1.0):  # extending: P->A fills the piston side; retracting: P->B fills the ring side
        if excess(sign) < 0:
            raise ValueError(f"the fully open valve moves joint {joint} slower than {speed!r} rad/s at q = {q!r} rad")
        c0 = sign * scipy.optimize.brentq(lambda a: excess(sign * a), 1e-6, 1.0, xtol=1e-9)
        openings.append(float(c0))
        plants.append(polarity * siso(flowing(c0), joint))
    return DesignPlants((openings[0], openings[1]), (plants[0], plants[1]), polarity * siso(rest, joint))


@dataclasses.dataclass(frozen=True)
class PointDesign:
    """The tuned PID of one joint at one point, with its step metrics on the closed-valve plant."""

    plants: DesignPlants
    tuning: Tuning
    closed: StepMetrics


def tune_points(*, spec: Specification = Specification(), params: HydraulicParams | None = None,
                gait: CycloidGait = CycloidGait(), seed: int = 0, maxiter: int = 60,
                points: tuple[np.ndarray, ...] = POINTS) -> tuple[tuple[PointDesign, PointDesign], ...]:
    """Tune hip and knee at each point: ``((hip, knee) per point)``."""
    speeds = walking_speeds(gait, points)
    out = []
    for i, q in enumerate(points):
        pair = []
        for joint in (0, 1):
            plants = design_plants(q, joint, float(speeds[i, joint]), params=params)
            tuned = tune(list(plants.flowing), spec=spec, seed=seed, maxiter=maxiter)
            pair.append(PointDesign(plants, tuned, step_metrics(discretise(plants.closed), tuned.gains, spec=spec)))
        out.append((pair[0], pair[1]))
    return tuple(out)
