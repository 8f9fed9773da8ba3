"""Soak: 10⁶ steps of random valve commands (a new uniform command in [-1, 1] every step) in each scene.

Prints, per scene, the worst excursion of each joint beyond its range, MuJoCo's warning count and the time taken;
fails (exit 1) on a non-finite value, a MuJoCo warning (``BlowUpError``) or an excursion above 3.5°.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rollout import rollout
from hyq_mj.leg import scenes

LIMIT = 3.5  # deg beyond the joint range


def soak(scene: str, steps: int, seed: int, *, chunk: int = 20_000) -> np.ndarray:
    """(2,) the worst excursion of hip and knee beyond their ranges over ``steps`` random steps, deg."""
    rng = np.random.default_rng(seed)
    lo, hi = scenes.leg().joint_range.T
    engine = Engine(scene)
    worst = np.zeros(2)
    for c in range(max(1, steps // chunk)):
        traj = rollout(rng.uniform(-1.0, 1.0, (min(chunk, steps), 2)), engine=engine, reset=c == 0)
        if not (np.all(np.isfinite(traj.pressures)) and np.all(np.isfinite(traj.q))):
            raise SystemExit(f"{scene}: a non-finite value in chunk {c}")
        worst = np.maximum(worst, np.degrees(np.maximum(lo - traj.q[0], traj.q[0] - hi)).max(axis=0))
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    failed = False
    for scene in scenes.SCENES:
        start = time.perf_counter()
        worst = soak(scene, args.steps, args.seed)
        ok = worst.max() <= LIMIT
        failed |= not ok
        print(f"{scene:7} {args.steps} steps: beyond range hip {worst[0]:.2f}°, knee {worst[1]:.2f}° (limit {LIMIT}°), "
              f"no MuJoCo warning, {time.perf_counter() - start:.1f} s{'' if ok else '  FAIL'}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
