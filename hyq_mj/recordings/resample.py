"""Resampling onto the simulator's 1 kHz grid: commands held (zero-order hold, as the valve driver holds them),
measurements interpolated linearly."""

from __future__ import annotations

import numpy as np

RATE = 1000.0  # Hz: the simulator's step
JITTER = 1e-6  # s: steps within this of 1/RATE count as regular (no resampling)


def is_regular(time: np.ndarray, *, rate: float = RATE, jitter: float = JITTER) -> bool:
    """True if every step of ``time`` (T,) s is 1/``rate`` within ``jitter`` s."""
    step = np.diff(np.asarray(time, dtype=float))
    return bool(step.size) and bool(np.all(np.abs(step - 1.0 / rate) <= jitter))


def grid(start: float, stop: float, *, rate: float = RATE) -> np.ndarray:
    """(N,) times ``start + k/rate`` s from ``start`` up to ``stop`` (inclusive within 1e-9 s)."""
    count = int(np.floor((stop - start) * rate + 1e-6)) + 1
    return start + np.arange(count) / rate


def hold(time: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Zero-order hold: at each of ``at`` (N,) s, the last of ``values`` (T,) sampled at or before it (the first
    value before ``time[0]``)."""
    index = np.searchsorted(time, at + 1e-9, side="right") - 1
    return np.asarray(values)[np.clip(index, 0, len(time) - 1)]


def linear(time: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (T,) sampled at ``time`` (T,) s onto ``at`` (N,) s; where a point of
    ``at`` is a sample time (within 1 ns), the sample itself."""
    values = np.asarray(values)
    out = np.interp(at, time, values)
    after = np.clip(np.searchsorted(time, at), 0, len(time) - 1)
    before = np.clip(after - 1, 0, len(time) - 1)
    nearest = np.where(np.abs(time[after] - at) < np.abs(time[before] - at), after, before)
    exact = np.abs(time[nearest] - at) <= 1e-9
    out[exact] = values[nearest[exact]]
    return out


def describe(time: np.ndarray) -> str:
    """The sampling of ``time`` (T,) s in words, for the loader's notes."""
    step = np.diff(time)
    median = float(np.median(step))
    spread = float(np.max(step) - np.min(step))
    regular = "regular" if spread <= JITTER else f"irregular, steps {np.min(step) * 1e3:.4g}-{np.max(step) * 1e3:.4g} ms"
    return f"{1.0 / median:.6g} Hz median ({regular})"
