"""The walking reference of the paper's §4.2: a composite cycloid foot path and the leg's inverse kinematics."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hyq_mj import _validate
from hyq_mj.geometry import JOINT_RANGE

FEMUR = 0.3  # m, paper §2.1
TIBIA = 0.3  # m, paper §2.1


@dataclasses.dataclass(frozen=True)
class CycloidGait:
    """Foot trajectory of a slowly walking leg (Sakakibara et al. 1990), in the hip frame (x forward, z up), SI units.

    The cycle starts at lift-off: the swing lasts ``(1 - duty_factor) · period``; the foot travels over the ground
    along a cycloid, at rest there at lift-off and touch-down (zero velocity and acceleration), and rises by ``lift``;
    in stance it moves back in the hip frame in a straight line at the body speed, ``height`` below the hip. In the
    hip frame the swing thus starts and ends at the stance speed: the reference has no corner.

    The defaults reproduce the joint ranges of the paper's Fig. 5 (hip 30.6-99.0°, knee 39.1-87.6° in the paper's
    convention, a 2 s cycle) with the datasheet's stride, lift and duty factor; the stance height is fitted to the
    ranges (an estimate).

    Attributes:
      stride: S, the foot's travel in the hip frame, m (datasheet: about 0.45).
      lift: H, m (datasheet: 0.07).
      period: T, s (paper Fig. 5: 2.0).
      duty_factor: stance fraction of the cycle (datasheet: 0.5).
      height: stance depth of the foot below the hip, m (fit to Fig. 5's ranges: 0.503).
      offset: x of the middle of the stride, m (0: centred under the hip).
    """

    stride: float = 0.45
    lift: float = 0.07
    period: float = 2.0
    duty_factor: float = 0.5
    height: float = 0.503
    offset: float = 0.0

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
