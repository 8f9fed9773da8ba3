"""Refining a fit whose parameter trades with the windows' start states beyond first order (a sensor delay): a scan
of its value, each judged from start states refitted under it."""

from __future__ import annotations

import dataclasses
import time
from typing import Sequence

import numpy as np

from hyq_mj.diagnose.candidates import model
from hyq_mj.diagnose.fit import Fit, Windowset, fit_at, window_cost
from hyq_mj.engine.effects.base import Effect

SCANNED = ("sensor_delay",)
"""Candidates whose one parameter trades with the windows' start states beyond first order: a delay moves every
transition by as much as a start state fitted to the head can, so the first-order profile of the start states
(``diagnose.profile``) misjudges it, and a least-squares refit stops short (on the steps of tuning seed 325 a hidden
5.57 ms at 4.1 ms, where the cost from start states refitted under each delay is least near 6 ms). ``scan`` refines
their fits."""
SCAN_STEPS = (-1.0, 0.0, 1.0, 2.0, 3.0, 4.0)
"""The scan's values: the fitted one moved by these many typical scales (1 ms for a delay; the refits fell 1.5-2.4 ms
short on the tuning steps)."""


def restarted_cost(windows: Windowset, effects: Sequence[Effect]) -> tuple[float, Windowset | None]:
    """The training cost (``window_cost``, summed) of the model ``effects`` on ``windows`` from start states refitted
    under it (no first-order profile), and those windows; infinite (and None) where the engine refuses the model or
    the cost is not finite."""
    try:
        own = windows.restarted(effects)
        r = own.residuals(own.predict([tuple(effects)]))[0]
    except (ValueError, RuntimeError, ArithmeticError):
        return float("inf"), None
    cost = float(np.sum(window_cost(np.sum(r * r, axis=(1, 2)), own.counts)))
    return (cost, own) if np.isfinite(cost) else (float("inf"), None)


def scan(windows: Windowset, fitted: Fit) -> tuple[Fit, Windowset | None]:
    """``fitted`` (one candidate of ``SCANNED``, one parameter) refined on the training ``windows``: its value moved
    by ``SCAN_STEPS`` typical scales inside the bounds, each judged from start states refitted under it, then the
    vertex of the parabola through the best and its neighbours (a least at an end of the grid is kept as it is).
    Returns the ``Fit`` at the least of these (``fit_at``: its std from the Jacobian there) and the windows restarted
    under it and profiled; ``(fitted, None)`` where the fitted value stays the least or no cost is finite."""
    if len(fitted.candidates) != 1 or fitted.candidates[0].name not in SCANNED or len(fitted.candidates[0].keys) != 1:
        raise ValueError(f"scan refines one-parameter fits of {', '.join(SCANNED)}, got {fitted.label}")
    (c,) = fitted.candidates
    t0 = time.perf_counter()
    v, s = float(fitted.values[0][0]), float(c.scale[0])
    grid = sorted({float(np.clip(v + k * s, c.lower[0], c.upper[0])) for k in SCAN_STEPS})
    judged = [restarted_cost(windows, model([(c, np.array([g]))])) for g in grid]
    i = int(np.argmin([cost for cost, _ in judged]))
    if 0 < i < len(grid) - 1 and all(np.isfinite(cost) for cost, _ in judged[i - 1 : i + 2]):
        (a, b, d), (fa, fb, fd) = grid[i - 1 : i + 2], [cost for cost, _ in judged[i - 1 : i + 2]]
        den = (b - a) * (fb - fd) - (b - d) * (fb - fa)
        if den != 0.0:  # b is the least of the three: the parabola through them opens upwards, its vertex in [a, d]
            vertex = float(np.clip(b - 0.5 * ((b - a) ** 2 * (fb - fd) - (b - d) ** 2 * (fb - fa)) / den, a, d))
            if abs(vertex - b) > 0.05 * s:  # not a value already judged
                grid.append(vertex)
                judged.append(restarted_cost(windows, model([(c, np.array([vertex]))])))
    k = int(np.argmin([cost for cost, _ in judged]))
    (cost, own), best = judged[k], grid[k]
    if not np.isfinite(cost) or own is None or best == v:
        return fitted, None
    chosen = own.profiled(model([(c, np.array([best]))]))
    found = fit_at(chosen, (c,), [np.array([best])])
    return dataclasses.replace(found, evaluations=fitted.evaluations + found.evaluations,
                               elapsed_s=fitted.elapsed_s + time.perf_counter() - t0,
                               status=f"scanned: {len(judged)} values, each from start states refitted under it"), chosen
