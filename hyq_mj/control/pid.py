"""The paper's digital PID (eq. 16-19), one per joint, at the 1 kHz control rate."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hyq_mj import _validate
from hyq_mj.leg.scenes import CONTROL_TIMESTEP


@dataclasses.dataclass(frozen=True)
class PIDGains:
    """Gains of the parallel PID for (hip, knee), on an error in rad and an output in normalised valve command.

    Multiply by 10 V (``ValveParams.full_scale_voltage``) for volts: ``kp = 0.12`` here is 1.2 V/rad.

    Attributes:
      kp: (2,) proportional gains, 1/rad.
      ki: (2,) integral gains, 1/(rad·s).
      kd: (2,) derivative gains, s/rad.
    """

    kp: tuple[float, float]
    ki: tuple[float, float]
    kd: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            value = _validate.pair(getattr(self, name), f"PIDGains.{name}", "normalised command per rad")
            if min(value) < 0:
                raise ValueError(f"PIDGains.{name} must be >= 0 (hip, knee), got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)

    def scaled(self, factors: tuple[float, float]) -> "PIDGains":
        """All three gains of each joint times its factor (hip, knee)."""
        f = np.asarray(factors, dtype=float)
        return PIDGains(kp=tuple(np.multiply(self.kp, f)), ki=tuple(np.multiply(self.ki, f)),
                        kd=tuple(np.multiply(self.kd, f)))


class DigitalPID:
    """``u_k = P_k + I_k + D_k`` with (eq. 17-19)

    - ``P_k = kp e_k``,
    - ``I_k = I_{k-1} + ki Ts (e_k + e_{k-1}) / 2`` (trapezoidal),
    - ``D_k = kd (e_k - e_{k-1}) / Ts`` (first-order difference).

    With ``limit`` set, the output is clipped to ±limit and the integral stops growing while the output is
    clipped in the direction of the error (conditional integration); ``limit=None`` is the paper's plain form.

    ``retune(gains, transfer=...)`` changes the gains from the next sample on, in one of three ways:

    - ``"ramp"``: the gains move linearly to the new ones over ``ramp_samples`` samples, so the output changes
      gradually and the integral keeps its meaning (no kick, no bias);
    - ``"bumpless"``: the gains change at once and the integral absorbs the difference so that the output at that
      sample equals the old gains' output (classic bumpless transfer; the integral then holds a bias that decays
      slowly);
    - ``"step"``: the gains change at once (the output may jump).

    Args:
      gains: the PID gains.
      sample_time: Ts, s.
      limit: output bound (normalised command), or None.
    """

    def __init__(self, gains: PIDGains, sample_time: float = CONTROL_TIMESTEP, *,
                 limit: float | None = 1.0) -> None:
        if not (isinstance(sample_time, (int, float)) and math.isfinite(sample_time) and sample_time > 0):
            raise ValueError(f"sample_time must be a finite number > 0 s, got {sample_time!r}")
        if limit is not None and not (isinstance(limit, (int, float)) and math.isfinite(limit) and limit > 0):
            raise ValueError(f"limit must be a finite number > 0 or None, got {limit!r}")
        if not isinstance(gains, PIDGains):
            raise TypeError(f"gains must be PIDGains, got {type(gains).__name__}")
        self.gains = gains
        self.sample_time = float(sample_time)
        self.limit = limit
        self._k = _stack(gains)  # (3, 2): kp, ki, kd in use, per joint
        self.reset()

    def reset(self) -> None:
        """Forget the integral, the previous error (the first derivative term is then zero) and any transfer."""
        self.integral = np.zeros(2)
        self._previous: np.ndarray | None = None
        self._ramp: tuple[np.ndarray, np.ndarray, int, int] | None = None  # start, target, samples, done
        self._rebase: np.ndarray | None = None  # bumpless target, applied at the next sample

    def retune(self, gains: PIDGains, *, transfer: str = "ramp", ramp_samples: int = 50) -> None:
        """Use ``gains`` from the next sample on; ``transfer`` is ``"ramp"``, ``"bumpless"`` or ``"step"``."""
        if not isinstance(gains, PIDGains):
            raise TypeError(f"gains must be PIDGains, got {type(gains).__name__}")
        if not (isinstance(ramp_samples, int) and ramp_samples >= 1):
            raise ValueError(f"ramp_samples must be a whole number >= 1, got {ramp_samples!r}")
        target = _stack(gains)
        self.gains = gains
        self._ramp = self._rebase = None
        if transfer == "step":
            self._k = target
        elif transfer == "bumpless":
            self._rebase = target
        elif transfer == "ramp":
            self._ramp = (self._k.copy(), target, ramp_samples, 0)
        else:
            raise ValueError(f"transfer must be 'ramp', 'bumpless' or 'step', got {transfer!r}")

    def __call__(self, error: np.ndarray) -> np.ndarray:
        """Output (2,) for the tracking error (2,), rad (reference minus measurement)."""
        e = np.asarray(error, dtype=float)
        if e.shape != (2,) or not np.all(np.isfinite(e)):
            raise ValueError(f"the PID error must be two finite numbers (hip, knee) in rad, got {error!r}")
        previous = e if self._previous is None else self._previous
        if self._ramp is not None:
            start, target, samples, done = self._ramp
            done += 1
            self._k = start + (target - start) * (done / samples)
            self._ramp = None if done == samples else (start, target, samples, done)
        ts = self.sample_time
        kp, ki, kd = self._k
        integral = self.integral + ki * ts * 0.5 * (e + previous)
        u = kp * e + integral + kd * (e - previous) / ts
        if self._rebase is not None:  # bumpless: the new gains' integral absorbs the difference
            self._k, self._rebase = self._rebase, None
            integral = u - self._k[0] * e - self._k[2] * (e - previous) / ts
        if self.limit is not None:
            clipped = np.clip(u, -self.limit, self.limit)
            winding = (clipped != u) & (np.sign(e) == np.sign(u))
            integral = np.where(winding, self.integral, integral)
            u = clipped
        self.integral = integral
        self._previous = e
        return u


def _stack(gains: PIDGains) -> np.ndarray:
    return np.array([gains.kp, gains.ki, gains.kd], dtype=float)
