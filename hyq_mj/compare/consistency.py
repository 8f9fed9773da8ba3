"""Sensor consistency: whether the residuals still depend on the inputs, and at which lag (a delay).

Two checks, after MATLAB's ``resid``:

- ``correlations``: the whiteness of each channel's replay residual (its autocorrelation at lags 1..``lags``) and
  its cross-correlation with each valve command at lags -``lags``..``lags``, pooled over the replay windows, each
  against ``resid``'s 99 % bound: 2.58/√N for the autocorrelation, 2.58·√(Σ R_r(τ)R_u(τ)/N) for the
  cross-correlation (the residual's and the input's normalised autocorrelations);
- ``delay_scan``: the lag that best aligns the sensors with the commands. The spools come from the commands and
  everything else from the sensors, so the chambers' continuity is where a sensor delay shows: the spools are
  shifted by each lag in turn and the lag whose continuity residuals are smallest,
  relative to their noise floor, is the estimate (refined between samples by a parabola).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.compare import equations as eq
from hyq_mj.compare.windows import Windows

BOUND = 2.58  # the 99 % quantile of the normal distribution, as resid's default confidence


@dataclasses.dataclass(frozen=True)
class Correlation:
    """``resid``'s tests for one channel's residual.

    Attributes:
      channel: the channel.
      autocorrelation: (lags,) at lags 1..lags.
      whiteness_bound: 2.58/√N.
      white: whether every autocorrelation lies within the bound.
      cross: input name -> (2·lags + 1,) cross-correlation at lags -lags..lags (positive: the input leads).
      cross_bound: input name -> the bound.
      worst_lag: input name -> the lag (s) of the largest |cross-correlation|.
      independent: whether every cross-correlation lies within its bound.
    """

    channel: str
    autocorrelation: np.ndarray
    whiteness_bound: float
    white: bool
    cross: dict[str, np.ndarray]
    cross_bound: dict[str, float]
    worst_lag: dict[str, float]
    independent: bool


def _centred(values: np.ndarray, slices: list[slice]) -> list[np.ndarray]:
    return [values[sl] - np.mean(values[sl]) for sl in slices]


def _autocorrelation(segs: list[np.ndarray], lags: int) -> np.ndarray:
    """(lags,) the pooled normalised autocorrelation at lags 1..lags."""
    energy = sum(float(s @ s) for s in segs) or 1.0
    return np.array([sum(float(s[:-t] @ s[t:]) for s in segs) / energy for t in range(1, lags + 1)])


def correlations(residual: np.ndarray, names: tuple[str, ...], u: np.ndarray, windows: Windows, *,
                 lags: int = 25, dt: float = 1e-3) -> list[Correlation]:
    """``resid``'s whiteness and independence tests of every channel's residual (T, C) against the commands u
    (T, 2), pooled over the windows' evaluated parts (each centred)."""
    slices = [windows.evaluated(k) for k in range(len(windows))]
    slices = [sl for sl in slices if sl.stop - sl.start > 2 * lags]
    if not slices:
        return []
    n = sum(sl.stop - sl.start for sl in slices)
    inputs = {"u_hip": _centred(u[:, 0], slices), "u_knee": _centred(u[:, 1], slices)}
    out = []
    for c, name in enumerate(names):
        segs = _centred(residual[:, c], slices)
        energy = sum(float(s @ s) for s in segs) or 1.0
        auto = _autocorrelation(segs, lags)
        rr = np.concatenate([auto[::-1], [1.0], auto])
        bound_w = BOUND / np.sqrt(n)
        cross, bounds, worst = {}, {}, {}
        independent = True
        for iname, useg in inputs.items():
            ue = sum(float(x @ x) for x in useg)
            if ue <= 0:
                continue
            cc = np.empty(2 * lags + 1)
            for i, t in enumerate(range(-lags, lags + 1)):
                total = sum(float(s[t:] @ x[: x.size - t]) if t >= 0 else float(s[: s.size + t] @ x[-t:])
                            for s, x in zip(segs, useg))
                cc[i] = total / np.sqrt(energy * ue)
            ua = _autocorrelation(useg, lags)
            uu = np.concatenate([ua[::-1], [1.0], ua])
            bound = BOUND * np.sqrt(max(float(rr @ uu), 1e-12) / n)
            cross[iname], bounds[iname] = cc, float(bound)
            worst[iname] = float((int(np.argmax(np.abs(cc))) - lags) * dt)
            independent &= bool(np.all(np.abs(cc) <= bound))
        out.append(Correlation(channel=name, autocorrelation=auto, whiteness_bound=float(bound_w),
                               white=bool(np.all(np.abs(auto) <= bound_w)), cross=cross, cross_bound=bounds,
                               worst_lag=worst, independent=independent))
    return out


@dataclasses.dataclass(frozen=True)
class DelayScan:
    """The lag between commands and sensors that best explains the chambers' continuity.

    Attributes:
      lags: (L,) the lags tried, s (positive: the sensors lag the commands).
      cost: (L,) the continuity residuals' mean square at each lag, over their noise floor's.
      delay: the best lag, s (between samples by a parabola through the best three).
      gain: cost at zero lag over the cost at the best lag (1: no lag does better).
    """

    lags: np.ndarray
    cost: np.ndarray
    delay: float
    gain: float


def shifted(u: np.ndarray, lag: int) -> np.ndarray:
    """``u`` (T, ...) delayed by ``lag`` samples (advanced for negative), the end values held."""
    if lag == 0:
        return u
    out = np.empty_like(u)
    if lag > 0:
        out[lag:], out[:lag] = u[:-lag], u[0]
    else:
        out[:lag], out[lag:] = u[-lag:], u[-1]
    return out


def delay_scan(prep: eq.Prepared, noise: dict[str, float], mask: np.ndarray, *, max_lag: int = 30,
               dt: float = 1e-3) -> DelayScan:
    """Scan lags of the commands against the sensors in ``prep`` (the measured motion, prepared, with the spool
    from the recorded commands). The spool filter is linear and time-invariant, so the spool of shifted commands
    is the shifted spool (the spool at rest before the first command, as ``signals.spool_history`` starts it).

    Args:
      prep: the measured motion, prepared (``equations.prepare``).
      noise: continuity equation name -> the rms of its residual at the noise floor (m³/s).
      mask: (T,) the samples to judge (the replay's evaluated samples).
      max_lag: samples each way.
    """
    lags = np.arange(-max_lag, max_lag + 1)
    cost = np.empty(lags.size)
    for i, lag in enumerate(lags):
        res = eq.continuity(prep, eq.valve_flows(prep, shifted(prep.motion.spool, int(lag))))
        cost[i] = np.mean([np.mean(res[n][mask] ** 2) / max(noise[n], 1e-30) ** 2 for n in res])
    best = int(np.argmin(cost))
    delay = float(lags[best])
    if 0 < best < lags.size - 1:
        a, b, c = cost[best - 1], cost[best], cost[best + 1]
        curvature = a - 2 * b + c
        if curvature > 0:
            delay += 0.5 * (a - c) / curvature
    zero = cost[lags.size // 2]
    return DelayScan(lags=lags * dt, cost=cost, delay=delay * dt, gain=float(zero / max(cost[best], 1e-300)))
