"""Cost of ``Simulator.step`` against a bare ``mujoco.mj_step`` on the same model, measured side by side.

Both loops run in this process, interleaved in rounds, and each figure is the median over the rounds, so that load
from other processes affects both alike. Target: ratio at most 2 (goal 1.5).

    python scripts/bench_step.py [--steps 20000] [--rounds 7] [--scene fixed|slider]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from hyq_mj import Simulator
from hyq_mj.engine.effects import EFFECTS


def _bare(sim: Simulator, steps: int) -> float:
    m, d = sim.model, sim.data
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return (time.perf_counter() - start) / steps


def _full(sim: Simulator, steps: int, u: np.ndarray) -> float:
    step = sim.step
    start = time.perf_counter()
    for _ in range(steps):
        step(u)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per round (default 20000)")
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds (default 7)")
    parser.add_argument("--scene", choices=("fixed", "slider"), default="fixed")
    args = parser.parse_args()
    sim = Simulator(args.scene)
    nulls = Simulator(args.scene, effects=[cls.null() for cls in EFFECTS.values()])  # every effect, at its null
    bare_sim = Simulator(args.scene)  # same model; stepped by mj_step alone with the ctrl it was reset with
    u = np.array([0.0, 0.0])
    _full(sim, 1000, u)
    _full(nulls, 1000, u)
    _bare(bare_sim, 1000)
    bare, full, null = [], [], []
    for _ in range(args.rounds):
        sim.reset()
        nulls.reset()
        bare_sim.reset()
        bare.append(_bare(bare_sim, args.steps))
        full.append(_full(sim, args.steps, u))
        null.append(_full(nulls, args.steps, u))
    b, f, n = statistics.median(bare), statistics.median(full), statistics.median(null)
    print(f"scene {args.scene}: {args.rounds} rounds of {args.steps} steps")
    print(f"bare mujoco.mj_step : {b * 1e6:7.2f} us/step")
    print(f"Simulator.step      : {f * 1e6:7.2f} us/step (1 ms of simulated time)")
    print(f"  with every effect at its null value: {n * 1e6:7.2f} us/step")
    print(f"ratio, no effect    : {f / b:7.2f} (target <= 1.5)")
    print(f"ratio, null effects : {n / b:7.2f} (target <= 2.0)")


if __name__ == "__main__":
    main()
