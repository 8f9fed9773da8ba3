"""Throughput of batched rollouts: simulated seconds per wall second for N = 1, 16, 256.

For each N, side by side in one run and interleaved in rounds (medians printed): ``BatchSimulator`` (MuJoCo batch + the hydraulic kernel over N), N single
``Simulator`` runs one after the other, and bare ``mujoco.batch.Batch`` stepping of the same model on the same threads
(with the new state's kinematics, ``stage=mjSTAGE_VEL``, which the hydraulics need). Goal: the batch with hydraulics
at least 70 % of bare.

    python scripts/bench_batch.py [--seconds 0.5] [--nthread 2]
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import mujoco.batch
import numpy as np

from hyq_mj import Simulator
from hyq_mj.leg import scenes as model
from hyq_mj.engine.batch import BatchSimulator
from hyq_mj.engine import effects as fx


def _rate(run, steps: int, nsim: int) -> float:
    start = time.perf_counter()
    run(steps)
    return nsim * steps * 1e-3 / (time.perf_counter() - start)  # simulated s per wall s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=0.5, help="simulated seconds per simulation (default 0.5)")
    parser.add_argument("--nthread", type=int, default=os.cpu_count(), help="batch threads (default: CPUs)")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds; medians are printed (default 5)")
    args = parser.parse_args()
    steps = int(args.seconds * 1000)
    print(f"{args.seconds} s per simulation, {args.nthread} threads; simulated s per wall s (higher is better)")
    print(f"{'N':>5} {'batch+hydraulics':>17} {'  every row its effects':>24} {'N x Simulator':>14} "
          f"{'bare batch':>11} {'vs bare':>8} {'effects vs bare':>16} {'vs singles':>11}")
    for nsim in (1, 16, 256):
        hyd = BatchSimulator(nsim=nsim, nthread=args.nthread)
        rows = _effect_rows(nsim, np.random.default_rng(0))
        varied = BatchSimulator(nsim=nsim, nthread=args.nthread, effects=rows)
        u = np.zeros((nsim, 2))

        def batched(n: int) -> None:
            for _ in range(n):
                hyd.step(u)

        def with_effects(n: int) -> None:
            for _ in range(n):
                varied.step(u)

        base, _ = model.load("fixed")
        bare = mujoco.batch.Batch(base, nsim=nsim, nthread=args.nthread)
        bare.reset(keyframe=0)

        def plain(n: int) -> None:
            for _ in range(n):
                bare.step(stage=mujoco.mjtStage.mjSTAGE_VEL)

        sims = [Simulator() for _ in range(min(nsim, 16))]  # time 16 and scale: the loop is linear in N

        def singles(n: int) -> None:
            for sim in sims:
                for _ in range(n):
                    sim.step((0.0, 0.0))

        batched(50), with_effects(50), plain(50), singles(50)
        rates = np.array([(_rate(batched, steps, nsim), _rate(with_effects, steps, nsim), _rate(plain, steps, nsim),
                           _rate(singles, steps, len(sims))) for _ in range(args.rounds)])
        r_hyd, r_fx, r_bare, r_single = np.median(rates, axis=0)
        print(f"{nsim:>5} {r_hyd:>17.1f} {r_fx:>24.1f} {r_single:>14.1f} {r_bare:>11.1f} {r_hyd / r_bare:>7.0%} "
              f"{r_fx / r_bare:>15.0%} {r_hyd / r_single:>10.1f}x")


def _effect_rows(nsim: int, rng: np.random.Generator) -> list[tuple]:
    """A different effect parameter set in every row: friction (levels and viscous), leaks, air, overlap."""
    return [(fx.Friction(coulomb=tuple(rng.uniform(0, 40, 2)), static=tuple(rng.uniform(40, 80, 2)),
                         viscous=tuple(rng.uniform(0, 300, 2))),
             fx.ExternalLeakage(conductance=rng.uniform(0, 1e-13, (2, 2))),
             fx.EntrainedAir(fraction=tuple(rng.uniform(0, 0.01, 2))),
             fx.ValveOverlap(size=tuple(rng.uniform(-0.02, 0.02, 2)))) for _ in range(nsim)]


if __name__ == "__main__":
    main()
