"""Least squares or CMA-ES for a friction fit, where stick-slip makes the cost rough (issue 11: choose by measurement).

``python scripts/bench_fit_method.py [--seeds 1019,1042,1011,1027] [--controller paper|p]`` takes blind cases that
hide a friction (LuGre with changed levels; tuning seeds) and fits the right joint's ``friction`` candidate on the
diagnosis's training windows two ways from the same start (one typical scale above the null value):
``scipy.optimize.least_squares`` as ``diagnose.fit`` runs it (8 evaluations, each one batch of 1 + P rows), and
CMA-ES from the ``cma`` package (``pip install cma``) on the same per-window cost, each generation one batch, at the
same number of rows and at four times as many. It prints, per case and method, the rows simulated, the training
cost, the held-out gain (fraction of the nominal held-out residual removed, start states from the nominal replay) and
the wall time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hyq_mj.blind.cases import case
from hyq_mj.blind.synth import CONTROLLERS, synthesise
from hyq_mj.compare.replay import replay
from hyq_mj.diagnose.candidates import applies, candidates, model
from hyq_mj.diagnose.fit import Windowset, equivalent, fit, window_cost
from hyq_mj.diagnose.run import MAX_HELD, MAX_TRAIN, split, spread


def _cost(windows: Windowset, rows: list) -> np.ndarray:
    """(R,) the per-window cost of each model of ``rows`` on ``windows``."""
    r2 = windows.residuals(windows.predict(rows)) ** 2
    return window_cost(r2.sum(axis=(2, 3)), windows.counts).sum(axis=-1)


def _gain(held: Windowset, effects: tuple) -> float:
    n = int(np.isfinite(held.observed).sum())
    before, after = (equivalent(c, n) for c in _cost(held, [(), effects]))
    return (before - after) / before


def _cma(train: Windowset, cand, rows: int, popsize: int, seed: int) -> tuple[np.ndarray, int]:
    import cma

    null, scale = cand.null, cand.scale
    lo, hi = (cand.lower - null) / scale, (cand.upper - null) / scale
    es = cma.CMAEvolutionStrategy(np.clip(np.ones(null.size), lo, hi), 1.0,
                                  {"bounds": [list(lo), list(hi)], "popsize": popsize, "seed": seed + 1,
                                   "verbose": -9})
    used = 0
    while used + popsize <= rows:
        zs = es.ask()
        rows_ = [model([(cand, null + np.asarray(z) * scale)]) for z in zs]
        ok = [applies(r) for r in rows_]  # a trial a law's own validation refuses costs more than any other
        costs = np.full(len(zs), np.inf)
        if any(ok):
            costs[np.flatnonzero(ok)] = _cost(train, [r for r, good in zip(rows_, ok) if good])
        costs[~np.asarray(ok)] = 10.0 * np.max(costs[np.asarray(ok)]) if any(ok) else 1e30
        es.tell(zs, list(costs))
        used += popsize
    return null + np.asarray(es.result.xbest) * scale, used


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--seeds", default="1019,1042,1011,1027", help="blind cases hiding a friction (comma-separated)")
    p.add_argument("--popsize", type=int, default=6, help="CMA-ES population (default 6)")
    p.add_argument("--controller", default="paper", choices=CONTROLLERS,
                   help="the recordings' lab loop (default paper, the blind benchmark's; the README's P-loop "
                        "figures were measured with p)")
    args = p.parse_args()
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        p.error(f"--seeds must be whole numbers separated by commas, got {args.seeds!r}")
    if args.popsize < 2:
        p.error(f"--popsize must be >= 2, got {args.popsize}")
    print("seed  excitation truth                method              rows  train cost  held-out gain  fitted (N, N·s/m)"
          "  wall s")
    for seed in seeds:
        c = case(seed, controller=args.controller)
        truth = c.truths[0] if c.truths else None
        if truth is None or truth.name != "friction":
            p.error(f"seed {seed} hides no single friction (it is a {c.kind} case): pick another")
        base = replay(synthesise(c.synthesis))
        trains, helds = split(len(base.windows))
        train = Windowset.of(base, spread(trains, MAX_TRAIN))
        held = Windowset.of(base, spread(helds, MAX_HELD))
        cand = [x for x in candidates(["friction"]) if x.joints == (truth.joint,)][0]
        head = f"{seed:<5} {c.synthesis.excitation:<10} {truth.label} {truth.value:6.1f} N"
        t0 = time.perf_counter()
        lsq = fit(train, [cand], start=[cand.null + cand.scale], max_evaluations=8, x_scale=1.0)
        rows = lsq.evaluations * (1 + cand.null.size)
        runs = [("least squares", lsq.values[0], rows, time.perf_counter() - t0)]
        for budget in (rows, 4 * rows):
            t0 = time.perf_counter()
            x, used = _cma(train, cand, budget, args.popsize, seed)
            runs.append((f"CMA-ES x{budget // rows}", x, used, time.perf_counter() - t0))
        for name, x, used, wall in runs:
            effects = model([(cand, x)])
            cost = float(_cost(train, [effects])[0])
            print(f"{head}  {name:<18} {used:5d}  {cost:10.0f}  {_gain(held, effects):13.3f}  "
                  f"{np.array2string(x, precision=1, separator=', '):>17}  {wall:6.1f}", flush=True)


if __name__ == "__main__":
    main()
