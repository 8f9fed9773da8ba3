"""The cost of recording a rollout: the engine's step alone, the step with the compiled recorder
(``engine.rollout.Recorder``), and the step with the per-field NumPy copies it replaced, side by side in one run and
interleaved in rounds (medians printed), for N rows over T steps.

    python scripts/bench_record.py [--steps 400] [--rows 16,64,256] [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rollout import Recorder


def _plain(engine: Engine, arrays: dict[str, np.ndarray], k: int) -> None:
    """The recorder before it was compiled: one NumPy copy per read-out."""
    e, a = engine, arrays
    a["time"][:, k] = e.time
    a["command"][:, k] = e.command
    a["q"][:, k] = e.q
    a["dq"][:, k] = e.dq
    a["pressures"][:, k] = e.chambers(L.PA, L.PB)
    a["supply_pressure"][:, k] = e.state[:, L.PS]
    a["spool"][:, k] = e.field(L.Z)
    a["hydraulic_force"][:, k] = e.field(L.FORCE)
    a["cylinder_force"][:, k] = e._ctrl[:, :2]
    a["piston_velocity"][:, k] = e.field(L.VELOCITY)
    a["chamber_flows"][:, k] = e.chambers(L.FLOW_A, L.FLOW_B)
    a["relief_flow"][:, k] = e.state[:, L.RELIEF_FLOW]
    a["qpos"][:, k] = e._qpos


def _run(engine: Engine, commands: np.ndarray, how: str) -> float:
    """Wall seconds to step ``engine`` through ``commands`` (N, T, 2), recording ``how``."""
    engine.reset()
    rec = Recorder(engine, commands.shape[1])
    t0 = time.perf_counter()
    for k in range(commands.shape[1]):
        engine.command[:] = commands[:, k]
        engine.advance()
        if how == "compiled":
            rec.record(k)
        elif how == "plain":
            _plain(engine, rec.arrays, k)
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=400, help="steps per rollout (default 400: a replay window)")
    p.add_argument("--rows", default="16,64,256", help="rows per batch, comma-separated (default 16,64,256)")
    p.add_argument("--rounds", type=int, default=5, help="interleaved rounds; medians are printed (default 5)")
    args = p.parse_args()
    try:
        rows = [int(r) for r in args.rows.split(",")]
    except ValueError:
        p.error(f"--rows must be whole numbers separated by commas, got {args.rows!r}")
    if min(rows) < 1 or args.steps < 1 or args.rounds < 1:
        p.error("--rows, --steps and --rounds must be whole numbers >= 1")
    print(f"{args.steps} steps per rollout, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}; "
          "simulated s per wall s (higher is better)")
    rng = np.random.default_rng(0)
    for n in rows:
        engine = Engine("fixed", n)
        commands = rng.uniform(-0.3, 0.3, (n, args.steps, 2))
        _run(engine, commands[:, :5], "compiled")  # compile and warm up
        times = {how: [] for how in ("step only", "compiled", "plain")}
        for _ in range(args.rounds):
            for how in times:
                times[how].append(_run(engine, commands, how))
        rate = {how: n * args.steps * 1e-3 / float(np.median(t)) for how, t in times.items()}
        print(f"N = {n:4d}: step only {rate['step only']:8.1f}, with the compiled recorder {rate['compiled']:8.1f}, "
              f"with the plain copies {rate['plain']:8.1f}; recording costs "
              f"{1 - rate['compiled'] / rate['step only']:.1%} compiled, {1 - rate['plain'] / rate['step only']:.1%} plain")


if __name__ == "__main__":
    main()
