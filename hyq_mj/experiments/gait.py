"""The walking reference of the paper's §4.2: a composite cycloid foot path and the leg's inverse kinematics."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import scipy.optimize

from hyq_mj import _validate
from hyq_mj.control.paper import OPERATING_POINTS
from hyq_mj.leg.conventions import HIP_OFFSET
from hyq_mj.leg import scenes

_LEG = scenes.leg()
FEMUR = _LEG.femur  # m, from the MJCF (paper §2.1: 0.3)
TIBIA = _LEG.tibia  # m, from the MJCF (paper §2.1: 0.3)
JOINT_RANGE = _LEG.joint_range  # rad, from the MJCF
JOINT_RANGE.flags.writeable = False
HOME = _LEG.home  # rad: the keyframe's posture (-30°, 60°)
HOME.flags.writeable = False
# Fig. 5's joint ranges as the datasheet reads them off the figure, paper convention, deg: (min, max) of hip, knee
FIG5_RANGES_DEG = ((31.0, 99.0), (39.0, 88.0))


@dataclasses.dataclass(frozen=True)
class CycloidGait:
    """Foot trajectory of a slowly walking leg (Sakakibara et al. 1990), in the hip frame (x forward, z up), SI units.

    The cycle starts at lift-off: the swing lasts ``(1 - duty_factor) · period``; the foot travels over the ground
    along a cycloid, at rest there at lift-off and touch-down (zero velocity and acceleration), and rises by ``lift``;
    in stance it moves back in the hip frame in a straight line at the body speed, ``height`` below the hip. In the
    hip frame the swing thus starts and ends at the stance speed: the reference has no corner.

    The defaults are ``fit_gait()``'s result, rounded to 0.1 mm: stride, lift, stance height and the stride's
    placement under the hip fitted by least squares to the paper's Fig. 5 and Table 2 (the joint ranges, hip 31-99°
    and knee 39-88°, and Table 2's three (θ_H, θ_K) pairs, each inside its own workspace), with Fig. 5's 2 s cycle and
    the datasheet's 50 % duty factor. ``gait_agreement()`` says how close they come; the composite cycloid cannot
    pass through PID 1's pair and span the ranges at once (README).

    Attributes:
      stride: S, the foot's travel in the hip frame, m (fit: 0.4289; datasheet: about 0.45).
      lift: H, m (fit: 0.0850; datasheet: 0.07).
      period: T, s (paper Fig. 5: 2.0).
      duty_factor: stance fraction of the cycle (datasheet: 0.5).
      height: stance depth of the foot below the hip, m (fit: 0.5033).
      offset: x of the middle of the stride, m (fit: -0.0168, i.e. 17 mm behind the hip; 0: centred under it).
    """

    stride: float = 0.4289
    lift: float = 0.0850
    period: float = 2.0
    duty_factor: float = 0.5
    height: float = 0.5033
    offset: float = -0.0168

    def __post_init__(self) -> None:
        _validate.positive(self, "stride", "m")
        _validate.non_negative(self, "lift", "m")
        _validate.positive(self, "period", "s")
        _validate.in_range(self, "duty_factor", 0.05, 0.95, "(fraction of the cycle)")
        _validate.positive(self, "height", "m")
        if not math.isfinite(self.offset):
            raise ValueError(f"CycloidGait.offset must be finite, got {self.offset!r} m")
        reach = math.hypot(abs(self.offset) + 0.5 * self.stride, self.height)
        if reach >= FEMUR + TIBIA or self.height - self.lift <= 0.05:
            raise ValueError(
                f"CycloidGait out of reach: the stride ends lie {reach:.3f} m from the hip (leg length "
                f"{FEMUR + TIBIA} m) or the lifted foot comes within 5 cm of the hip"
            )
        q = self.joint_angles(np.linspace(0.0, self.period, 401))
        lo, hi = JOINT_RANGE[:, 0], JOINT_RANGE[:, 1]
        if np.any(q < lo) or np.any(q > hi):
            raise ValueError(
                f"CycloidGait leaves the joint ranges: hip {np.degrees(q[:, 0].min()):.0f}..{np.degrees(q[:, 0].max()):.0f}°, "
                f"knee {np.degrees(q[:, 1].min()):.0f}..{np.degrees(q[:, 1].max()):.0f}° against "
                f"{np.degrees(JOINT_RANGE).round(0).tolist()}° (model convention)"
            )

    def foot(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Foot position (x, z), m, at times ``t`` in s (any shape; periodic)."""
        t = np.mod(np.asarray(t, dtype=float), self.period)
        t_swing = (1.0 - self.duty_factor) * self.period
        swing = t < t_swing
        phase = np.where(swing, t / t_swing, (t - t_swing) / (self.period - t_swing))
        back, s = self.offset - 0.5 * self.stride, self.stride
        # the cycloid is the foot's path over the ground (at rest there at lift-off and touch-down); the hip moves on
        # at the stance speed meanwhile, so in the hip frame the swing ends meet the stance line without a corner
        carried = s / (self.duty_factor * self.period) * t_swing  # m the hip travels during the swing
        x_swing = back + (s + carried) * (phase - np.sin(2 * np.pi * phase) / (2 * np.pi)) - carried * phase
        rise = np.where(
            phase < 0.5,
            phase - np.sin(4 * np.pi * phase) / (4 * np.pi),
            1.0 - phase + np.sin(4 * np.pi * phase) / (4 * np.pi),
        )
        x = np.where(swing, x_swing, back + s * (1.0 - phase))
        z = -self.height + np.where(swing, 2.0 * self.lift * rise, 0.0)
        return x, z

    def joint_angles(self, t: np.ndarray) -> np.ndarray:
        """Model joint angles (..., 2) in rad along the foot path at times ``t``."""
        return inverse_kinematics(*self.foot(t))


def forward_kinematics(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Foot position (x, z), m, in the hip frame for model angles ``q`` (..., 2) in rad."""
    q = np.asarray(q, dtype=float)
    hip, knee = q[..., 0], q[..., 1]
    x = -FEMUR * np.sin(hip) - TIBIA * np.sin(hip + knee)
    z = -FEMUR * np.cos(hip) - TIBIA * np.cos(hip + knee)
    return x, z


def inverse_kinematics(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Model angles (..., 2), rad, that put the foot at (x, z) m, with the knee flexed (pointing forward) as on HyQ's
    leg V1. A point out of reach is a ``ValueError``."""
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    r2 = x * x + z * z
    cos_knee = (r2 - FEMUR**2 - TIBIA**2) / (2 * FEMUR * TIBIA)
    if np.any(np.abs(cos_knee) > 1.0):
        raise ValueError(f"foot target out of reach: the leg reaches {FEMUR + TIBIA} m from the hip")
    knee = np.arccos(cos_knee)
    hip = np.arctan2(-x, -z) - np.arctan2(TIBIA * np.sin(knee), FEMUR + TIBIA * np.cos(knee))
    return np.stack([hip, knee], axis=-1)


def _paper_deg(q: np.ndarray) -> np.ndarray:
    """Paper angles in degrees from model angles in rad (conventions.paper_from_model, in degrees)."""
    return np.degrees(q + np.array([HIP_OFFSET, 0.0]))


def _hip_borders_deg(points_deg: np.ndarray) -> np.ndarray:
    """The workspaces' hip borders, deg (paper convention), decreasing: halfway between the points' hip angles, the
    rule of ``Workspaces.paper()``."""
    return 0.5 * (points_deg[:-1, 0] + points_deg[1:, 0])


def _workspace(hip_deg: np.ndarray, borders_deg: np.ndarray) -> np.ndarray:
    """Workspace index (0 = PID 1, at the highest hip angles) of each hip angle, deg, without hysteresis."""
    return np.sum(np.asarray(hip_deg)[..., None] < borders_deg, axis=-1)


@dataclasses.dataclass(frozen=True)
class GaitAgreement:
    """How a gait's cycle compares with Fig. 5's joint ranges and Table 2's operating points; paper convention, deg.

    The workspaces are chosen by the hip angle, with borders halfway between the points' hip angles (as
    ``Workspaces.paper()``, without hysteresis).

    Attributes:
      point_times: (P,) s: for each (θ_H, θ_K) pair, the time in the cycle at which the cycle comes nearest to it (in
        degrees) among the times the hip lies in that pair's workspace.
      point_errors: (P, 2) deg: the cycle's (θ_H, θ_K) at those times minus the pair.
      spans: (2, 2) deg: (min, max) of hip and knee over the cycle.
      span_errors: (2, 2) deg: ``spans`` minus the target ranges.
      workspace_spans: (P, 2, 2) deg: (min, max) of hip and knee while the hip lies in each workspace (the paper:
        the knee runs from 88° to 74° in PID 1's).
    """

    point_times: np.ndarray
    point_errors: np.ndarray
    spans: np.ndarray
    span_errors: np.ndarray
    workspace_spans: np.ndarray

    @property
    def worst_point_error(self) -> float:
        """The largest |angle error| at the points, deg."""
        return float(np.abs(self.point_errors).max())

    @property
    def worst_span_error(self) -> float:
        """The largest |error| of a range end, deg."""
        return float(np.abs(self.span_errors).max())


def _targets(points, ranges_deg) -> tuple[np.ndarray, np.ndarray]:
    points_deg = np.degrees(np.array([np.asarray(p, dtype=float) for p in points]))
    ranges = np.asarray(ranges_deg, dtype=float)
    if points_deg.ndim != 2 or points_deg.shape[1] != 2 or len(points_deg) < 1 or not np.all(np.isfinite(points_deg)):
        raise ValueError(f"points must be (θ_H, θ_K) pairs in rad, paper convention, got {points!r}")
    if np.any(np.diff(points_deg[:, 0]) >= 0):
        raise ValueError("points must be ordered as Table 2's rows: hip angles decreasing (PID 1 highest)")
    if ranges.shape != (2, 2) or not np.all(np.isfinite(ranges)) or np.any(ranges[:, 0] >= ranges[:, 1]):
        raise ValueError(f"ranges_deg must be (min, max) for hip and knee in deg, got {ranges_deg!r}")
    return points_deg, ranges


def gait_agreement(
    gait: CycloidGait,
    points: tuple[np.ndarray, ...] = OPERATING_POINTS,
    ranges_deg: tuple[tuple[float, float], tuple[float, float]] = FIG5_RANGES_DEG,
    *,
    samples: int = 4000,
) -> GaitAgreement:
    """Compare ``gait``'s cycle with the target ranges and the (θ_H, θ_K) pairs ``points`` (rad, paper convention,
    Table 2's by default); see ``GaitAgreement``. The cycle is sampled every ``period / samples`` and each pair's
    nearest approach refined between samples."""
    points_deg, ranges = _targets(points, ranges_deg)
    borders = _hip_borders_deg(points_deg)
    t = np.arange(samples) * (gait.period / samples)
    theta = _paper_deg(gait.joint_angles(t))
    spans = np.stack([theta.min(axis=0), theta.max(axis=0)], axis=-1)
    ws = _workspace(theta[:, 0], borders)
    times, errors, ws_spans = [], [], []
    for i, p in enumerate(points_deg):
        inside = np.flatnonzero(ws == i)
        if not inside.size:
            raise ValueError(f"the cycle never enters workspace {i + 1} (hip between its borders {borders.tolist()}°)")
        ws_spans.append(np.stack([theta[inside].min(axis=0), theta[inside].max(axis=0)], axis=-1))
        k = inside[np.argmin(np.sum((theta[inside] - p) ** 2, axis=1))]

        def distance(tk: float, p=p) -> float:
            return float(np.sum((_paper_deg(gait.joint_angles(tk)) - p) ** 2))

        dt = gait.period / samples
        best = scipy.optimize.minimize_scalar(distance, bounds=(t[k] - dt, t[k] + dt), method="bounded",
                                              options={"xatol": 1e-9})
        tk = float(best.x) if best.fun < distance(t[k]) and _workspace(
            _paper_deg(gait.joint_angles(best.x))[0], borders) == i else float(t[k])
        times.append(tk % gait.period)
        errors.append(_paper_deg(gait.joint_angles(tk)) - p)
    return GaitAgreement(np.array(times), np.array(errors), spans, spans - ranges, np.array(ws_spans))


def fit_gait(
    points: tuple[np.ndarray, ...] = OPERATING_POINTS,
    ranges_deg: tuple[tuple[float, float], tuple[float, float]] = FIG5_RANGES_DEG,
    *,
    period: float = 2.0,
    duty_factor: float = 0.5,
) -> tuple[CycloidGait, GaitAgreement]:
    """Fit the foot path's free quantities (stride, lift, stance height and the stride's placement under the hip) to
    the joint ranges ``ranges_deg`` (deg, paper convention, Fig. 5's by default) and the (θ_H, θ_K) pairs ``points``
    (rad, paper convention, Table 2's by default), each inside its own workspace (hip borders halfway between the
    points, as the gain scheduling's).

    Least squares in degrees (``scipy.optimize.least_squares``), every residual weighted alike: the four range ends
    of the cycle minus the targets, and for each pair the cycle's (θ_H, θ_K) at a time the fit chooses minus the
    pair, that time kept inside the pair's workspace. Deterministic: a fixed grid of starts, the best kept. A few seconds.
    ``CycloidGait()``'s defaults are this function's result for the paper's targets; it is not re-run on import.

    Returns:
      The fitted gait (unrounded) and its ``gait_agreement``.

    Raises:
      ValueError: for malformed targets, or when no start gives a gait within reach and the joint ranges.
    """
    points_deg, ranges = _targets(points, ranges_deg)
    borders = _hip_borders_deg(points_deg)
    n = len(points_deg)
    upper = np.concatenate([[np.inf], borders])  # each workspace's hip band (lower, upper), deg
    lower = np.concatenate([borders, [-np.inf]])
    t_grid = np.linspace(0.0, period, 2001)
    failed = np.full(4 + 3 * n, 1e3)

    def make(x: np.ndarray) -> CycloidGait:
        return CycloidGait(stride=float(x[0]), lift=float(x[1]), period=period, duty_factor=duty_factor,
                           height=float(x[2]), offset=float(x[3]))

    def residuals(v: np.ndarray) -> np.ndarray:
        try:
            gait = make(v[:4])
        except ValueError:  # out of reach or out of the joint ranges
            return failed
        theta = _paper_deg(gait.joint_angles(t_grid))
        at = _paper_deg(gait.joint_angles(v[4:]))
        outside = np.maximum(at[:, 0] - upper, 0.0) + np.maximum(lower - at[:, 0], 0.0)  # deg out of its workspace
        spans = np.stack([theta.min(axis=0), theta.max(axis=0)], axis=-1)
        return np.concatenate([(spans - ranges).ravel(), (at - points_deg).ravel(), 10.0 * outside])

    low = np.array([0.05, 0.0, 0.2, -0.3] + [0.0] * n)
    high = np.array([0.8, 0.3, 0.59, 0.3] + [period] * n)
    best = None
    for x0 in itertools.product((0.3, 0.45, 0.6), (0.05, 0.15), (0.45, 0.5), (-0.05, 0.05)):
        try:
            gait = make(np.array(x0))
        except ValueError:
            continue
        theta = _paper_deg(gait.joint_angles(t_grid))
        ws = _workspace(theta[:, 0], borders)
        if not all(np.any(ws == i) for i in range(n)):
            continue
        t0 = [t_grid[ws == i][np.argmin(np.sum((theta[ws == i] - points_deg[i]) ** 2, axis=1))] for i in range(n)]
        fit = scipy.optimize.least_squares(residuals, np.concatenate([x0, t0]), bounds=(low, high), x_scale="jac")
        if best is None or fit.cost < best.cost:
            best = fit
    if best is None or best.cost >= 0.5 * np.sum(failed**2):
        raise ValueError("fit_gait: no gait within reach and the joint ranges passes near these targets")
    gait = make(best.x[:4])
    return gait, gait_agreement(gait, points, ranges_deg)
