"""The paper's digital PID (eq. 16-19), one per joint, at the 1 kHz control rate."""

from __future__ import annotations

import dataclasses

import numpy as np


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
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (2,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"PIDGains.{name} must be two finite numbers >= 0 (hip, knee), got {value!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))


class DigitalPID:
    """``u_k = P_k + I_k + D_k`` with (eq. 17-19)

    - ``P_k = kp e_k``,
    - ``I_k = I_{k-1} + ki Ts (e_k + e_{k-1}) / 2`` (trapezoidal),
    - ``D_k = kd (e_k - e_{k-1}) / Ts`` (first-order difference).

    With ``limit`` set, the output is clipped to ±limit and the integral stops growing while the output is
    clipped in the direction of the error (conditional integration); ``limit=None`` is the paper's plain form.

    Args:
      gains: the PID gains.
      sample_time: Ts, s.
      limit: output bound (normalised command), or None.
    """

    def __init__(self, gains: PIDGains, sample_time: float = 1e-3, *, limit: float | None = 1.0) -> None:
        if not sample_time > 0:
            raise ValueError(f"sample_time must be > 0 s, got {sample_time!r}")
        if limit is not None and not limit > 0:
            raise ValueError(f"limit must be > 0 or None, got {limit!r}")
        self.gains = gains
        self.sample_time = float(sample_time)
        self.limit = limit
        self._kp = np.array(gains.kp)
        self._ki = np.array(gains.ki)
        self._kd = np.array(gains.kd)
        self.reset()

    def reset(self) -> None:
        """Forget the integral and the previous error (the first derivative term is then zero)."""
        self.integral = np.zeros(2)
        self._previous: np.ndarray | None = None

    def __call__(self, error: np.ndarray) -> np.ndarray:
        """Output (2,) for the tracking error (2,), rad (reference minus measurement)."""
        e = np.asarray(error, dtype=float)
        previous = e if self._previous is None else self._previous
        integral = self.integral + self._ki * self.sample_time * 0.5 * (e + previous)
        u = self._kp * e + integral + self._kd * (e - previous) / self.sample_time
        if self.limit is not None:
            clipped = np.clip(u, -self.limit, self.limit)
            winding = (clipped != u) & (np.sign(e) == np.sign(u))
            integral = np.where(winding, self.integral, integral)
            u = clipped
        self.integral = integral
        self._previous = e
        return u
