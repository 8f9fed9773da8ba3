"""Signal helpers of the comparison: the smoothing differentiator and the spool from the command history."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.signal import savgol_filter

from hyq_mj._jit import jit
from hyq_mj.hydraulics.valve import ValveParams
from hyq_mj.leg.scenes import CONTROL_TIMESTEP

SMOOTHING = 0.021  # s: the Savitzky-Golay window of the differentiator (21 samples at 1 kHz)
ORDER = 3  # its polynomial order


def window_samples(duration: float, dt: float = CONTROL_TIMESTEP, *, order: int = ORDER) -> int:
    """An odd number of samples covering about ``duration`` s, at least ``order + 2``."""
    n = max(order + 2, int(round(duration / dt)))
    return n if n % 2 else n + 1


def smooth(x: np.ndarray, *, deriv: int = 0, duration: float = SMOOTHING, order: int = ORDER,
           dt: float = CONTROL_TIMESTEP) -> np.ndarray:
    """Savitzky-Golay smoothing (``deriv=0``) or differentiation (``deriv=1, 2``) of ``x`` (T, ...) along time.

    A local polynomial of degree ``order`` over ``duration`` s (an odd number of samples), fitted at the ends too
    (``mode='interp'``); the derivative is in units of ``x`` per s^deriv. Series shorter than the window are
    smoothed over all their samples.
    """
    x = np.asarray(x, dtype=float)
    n = window_samples(duration, dt, order=order)
    if x.shape[0] < n:
        n = x.shape[0] if x.shape[0] % 2 else x.shape[0] - 1
    if n <= order:
        return np.gradient(x, dt, axis=0) if deriv == 1 else (np.zeros_like(x) if deriv else x.copy())
    return savgol_filter(x, n, order, deriv=deriv, delta=dt, axis=0, mode="interp")


def spool_history(u: np.ndarray, valves: Sequence[ValveParams], *, dt: float = CONTROL_TIMESTEP,
                  start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The spool positions and velocities the commands ``u`` (T, 2) give, from the valves' exact zero-order-hold
    spool filter (``ValveParams.spool_transition``), as the simulator integrates it: sample k is the state at the
    end of the step over which ``u[k]`` was held.

    Args:
      u: (T, 2) normalised commands, saturated to [-1, 1] as the engine does.
      valves: the (hip, knee) valve records.
      start: (2, 2) [joint, (z, dz/dt)] before the first sample; default the spool at rest at ``u[0]`` (its DC
        gain is 1).

    Returns:
      (z, zd): (T, 2) normalised positions and (T, 2) velocities, 1/s.
    """
    u = np.ascontiguousarray(np.clip(np.asarray(u, dtype=float), -1.0, 1.0))
    z = np.empty_like(u)
    zd = np.empty_like(u)
    for j, valve in enumerate(valves):
        phi, gamma = valve.spool_transition(dt)
        x0 = np.array([u[0, j], 0.0]) if start is None else np.array(start[j], dtype=float)
        _filter(u[:, j].copy(), phi, gamma, x0, z[:, j], zd[:, j])
    return z, zd


@jit
def _filter(u: np.ndarray, phi: np.ndarray, gamma: np.ndarray, x0: np.ndarray, z: np.ndarray,
            zd: np.ndarray) -> None:
    a, b = x0[0], x0[1]
    for k in range(u.shape[0]):
        a, b = phi[0, 0] * a + phi[0, 1] * b + gamma[0] * u[k], phi[1, 0] * a + phi[1, 1] * b + gamma[1] * u[k]
        z[k] = a
        zd[k] = b
