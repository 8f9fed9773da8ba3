"""Integral performance criteria of the paper's Table 3 (Åström and Hägglund 1995)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np


def nrmse(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray | float:
    """RMS error of ``estimate`` over the peak-to-peak range of ``truth``, per signal (time is axis 0): an array
    for (T, ...) signals, a float for (T,); inf where the truth is flat."""
    estimate, truth = np.asarray(estimate, dtype=float), np.asarray(truth, dtype=float)
    span = np.ptp(truth, axis=0)
    rms = np.sqrt(np.mean((estimate - truth) ** 2, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(span > 0, rms / np.where(span > 0, span, 1.0), np.inf)
    return float(out) if out.ndim == 0 else out


@dataclasses.dataclass(frozen=True)
class Criteria:
    """Tracking-error criteria of one joint over one window, in degrees.

    Attributes:
      IE: ∫ e dt, deg·s.
      IAE: ∫ |e| dt, deg·s.
      ISE: ∫ e² dt, deg²·s.
      RMS: sqrt(mean e²), deg.
      max: max |e|, deg.
    """

    IE: float
    IAE: float
    ISE: float
    RMS: float
    max: float

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


UNITS = {"IE": "deg·s", "IAE": "deg·s", "ISE": "deg²·s", "RMS": "deg", "max": "deg"}


def criteria(time: np.ndarray, error: np.ndarray) -> Criteria:
    """IE, IAE, ISE, RMS and max of ``error`` (rad, shape (T,)) sampled at ``time`` (s, shape (T,), increasing).

    The integrals use the trapezoidal rule over the samples; the error is converted to degrees first.
    """
    t = np.asarray(time, dtype=float)
    e = np.degrees(np.asarray(error, dtype=float))
    if t.ndim != 1 or e.shape != t.shape or t.size < 2:
        raise ValueError(f"time and error must be 1-D of the same length >= 2, got {t.shape} and {e.shape}")
    if not np.all(np.diff(t) > 0):
        raise ValueError("time must be strictly increasing")
    duration = t[-1] - t[0]
    ise = float(np.trapezoid(e * e, t))
    return Criteria(
        IE=float(np.trapezoid(e, t)),
        IAE=float(np.trapezoid(np.abs(e), t)),
        ISE=ise,
        RMS=math.sqrt(ise / duration),
        max=float(np.abs(e).max()),
    )
