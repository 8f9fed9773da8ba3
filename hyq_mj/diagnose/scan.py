"""Refining a fit whose parameter trades with the windows' start states beyond first order (a sensor delay, a payload
on a hold): a scan of its value, each judged from start states refitted under it."""

from __future__ import annotations

import dataclasses
import time
import types
from typing import Sequence

import numpy as np

from hyq_mj.diagnose.candidates import Candidate, model
from hyq_mj.diagnose.fit import Fit, Windowset, fit_at, window_cost
from hyq_mj.engine.effects.base import Effect


@dataclasses.dataclass(frozen=True)
class Grid:
    """The values a scan judges around a fitted value ``v``: ``v + k s`` for the ``steps`` k in typical scales
    ``s`` of the parameter, or ``v f`` for the ``steps`` f where ``relative``; and, wherever ``v`` is, the null
    value plus each of the ``absolute`` typical scales.

    Attributes:
      steps: (G,) the steps, 0 (or 1 where ``relative``) among them: the fitted value itself.
      relative: whether the steps are factors of the fitted value.
      absolute: (A,) typical scales from the null value, judged too: a least the fit could not reach from its start.
    """

    steps: tuple[float, ...]
    relative: bool = False
    absolute: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if len(self.steps) < 3 or not all(np.isfinite(self.steps)):
            raise ValueError(f"a scan's grid needs at least three finite steps, got {self.steps}")
        if (1.0 if self.relative else 0.0) not in self.steps:
            raise ValueError(f"a scan's grid must hold the fitted value itself (step {1.0 if self.relative else 0.0})")
        if self.relative and min(self.steps) <= 0.0:
            raise ValueError(f"a relative grid's factors must be positive, got {self.steps}")

    def values(self, c: Candidate, v: float) -> list[float]:
        """The sorted distinct values of the ``steps`` for candidate ``c`` (one parameter) fitted at ``v``, inside
        its bounds."""
        raw = [v * f for f in self.steps] if self.relative else [v + k * float(c.scale[0]) for k in self.steps]
        return sorted({float(np.clip(x, c.lower[0], c.upper[0])) for x in raw})

    def probes(self, c: Candidate, v: float) -> list[float]:
        """The sorted distinct ``absolute`` values for ``c`` inside its bounds that ``values(c, v)`` does not hold."""
        own = set(self.values(c, v))
        raw = {float(np.clip(c.null[0] + k * c.scale[0], c.lower[0], c.upper[0])) for k in self.absolute}
        return sorted(raw - own)


SCANNED = types.MappingProxyType({
    "sensor_delay": Grid((-1.0, 0.0, 1.0, 2.0, 3.0, 4.0)),
    "payload_mass": Grid((0.9, 1.0, 1.1, 1.2, 1.35, 1.5, 1.7), relative=True, absolute=(1.0, 2.0, 3.0, 5.0, 10.0)),
})
"""The candidates whose one parameter trades with the windows' start states beyond first order, so that the
first-order profile of the start states (``diagnose.profile``) misjudges it and a least-squares refit stops short,
and the grid ``scan`` refines their fits on.

- A delay moves every transition by as much as a start state fitted to the head can: on the steps of tuning seed
  325 a hidden 5.57 ms was refitted at 4.1 ms, where the cost from start states refitted under each delay is least
  near 6 ms. Its grid is -1 to +4 typical scales (1 ms): the refits fell 1.5-2.4 ms short on the tuning steps.
- A payload on a hold changes the load the loop holds, which start velocities and pressures fitted to each head
  take up: on development seed 532 (a hold, 2.35 kg hidden) the profiled training cost was least near 1.2 kg and
  the refit stopped at 1.67 kg, while from start states refitted under each mass the cost is least at the truth.
  The refits on holds fell up to 39 % short (10 % on seed 250, 29 % on 532, 39 % on tuning seed 2527), so its
  grid is 0.9 to 1.7 times the fitted mass; on the motions the payload fits were 0-8 % off. It also judges 0.2 to
  2 kg (1 to 10 typical scales, as ``run.RESTARTED_PROBES``): on a mix the cost from restarted start states can be
  flat from no payload to a third of the truth, where a fit started low stops (blind case 4049: 1.53 kg hidden, the
  fit at 0.32 kg, the cost flat to 0.5 kg and least near 1.5 kg); ``run.jumped`` then scans again around it."""


def restarted_costs(windows: Windowset, models: Sequence[Sequence[Effect]], *, batched: bool = True
                    ) -> list[tuple[float, Windowset | None]]:
    """Per model of ``models``, the training cost (``window_cost``, summed) on ``windows`` from start states
    refitted under it (no first-order profile), and those windows: one state fit for all
    (``Windowset.restarted_many``; one each unless ``batched``). Infinite (and None) where the engine refuses the
    model or the cost is not finite; where it refuses one, the others are fitted one by one."""
    try:
        owns: list[Windowset | None] = list(windows.restarted_many(models, batched=batched))
    except (ValueError, RuntimeError, ArithmeticError):
        owns = []
        for m in models:
            try:
                owns.append(windows.restarted(m))
            except (ValueError, RuntimeError, ArithmeticError):
                owns.append(None)
    out: list[tuple[float, Windowset | None]] = []
    for m, own in zip(models, owns):
        try:
            r = own.residuals(own.predict([tuple(m)]))[0] if own is not None else None
        except (ValueError, RuntimeError, ArithmeticError):
            r = None
        cost = float(np.sum(window_cost(np.sum(r * r, axis=(1, 2)), own.counts))) if r is not None else np.inf
        out.append((cost, own) if np.isfinite(cost) else (float("inf"), None))
    return out


def scans(fitted: Fit) -> bool:
    """Whether ``scan`` refines ``fitted``: one candidate of ``SCANNED``, with one parameter."""
    return len(fitted.candidates) == 1 and fitted.candidates[0].name in SCANNED and len(fitted.candidates[0].keys) == 1


def scan(windows: Windowset, fitted: Fit, *, batched: bool = True) -> tuple[Fit, Windowset | None]:
    """``fitted`` (one candidate of ``SCANNED``, one parameter) refined on the training ``windows``: its value moved
    over the candidate's ``Grid`` inside the bounds (its steps and its probes), each judged from start states
    refitted under it, then the vertex of the parabola through the best and its neighbours on the steps (a least at
    an end of the steps, or at a probe, is kept as it is).
    Returns the ``Fit`` at the least of these (``fit_at``: its std from the Jacobian there) and the windows restarted
    under it and profiled; ``(fitted, None)`` where the fitted value stays the least or no cost is finite. The grid's
    start states are one state fit (``restarted_costs``) unless not ``batched``."""
    if not scans(fitted):
        raise ValueError(f"scan refines one-parameter fits of {', '.join(SCANNED)}, got {fitted.label}")
    (c,) = fitted.candidates
    t0 = time.perf_counter()
    v = float(fitted.values[0][0])
    grid, probes = SCANNED[c.name].values(c, v), SCANNED[c.name].probes(c, v)
    judged = restarted_costs(windows, [model([(c, np.array([g]))]) for g in grid + probes], batched=batched)
    i = int(np.argmin([cost for cost, _ in judged]))
    grid += probes  # a least at a probe is kept as it is; one on the grid, with its neighbours there, refined
    if 0 < i < len(grid) - len(probes) - 1 and all(np.isfinite(cost) for cost, _ in judged[i - 1 : i + 2]):
        (a, b, d), (fa, fb, fd) = grid[i - 1 : i + 2], [cost for cost, _ in judged[i - 1 : i + 2]]
        den = (b - a) * (fb - fd) - (b - d) * (fb - fa)
        if den != 0.0:  # b is the least of the three: the parabola through them opens upwards, its vertex in [a, d]
            vertex = float(np.clip(b - 0.5 * ((b - a) ** 2 * (fb - fd) - (b - d) ** 2 * (fb - fa)) / den, a, d))
            if abs(vertex - b) > 0.05 * min(b - a, d - b):  # not a value already judged
                grid.append(vertex)
                judged += restarted_costs(windows, [model([(c, np.array([vertex]))])])
    k = int(np.argmin([cost for cost, _ in judged]))
    (cost, own), best = judged[k], grid[k]
    if not np.isfinite(cost) or own is None or best == v:
        return fitted, None
    chosen = own.profiled(model([(c, np.array([best]))]))
    found = fit_at(chosen, (c,), [np.array([best])])
    return dataclasses.replace(found, evaluations=fitted.evaluations + found.evaluations,
                               elapsed_s=fitted.elapsed_s + time.perf_counter() - t0,
                               status=f"scanned: {len(judged)} values, each from start states refitted under it"), chosen
