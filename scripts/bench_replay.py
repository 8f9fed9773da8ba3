"""Benchmark: the multiple-shooting replay of a 20 s recording with pressures (``hyq_mj.compare.replay``).

Makes a 20 s recording with the simulator (the ``pulses`` excitation: holds and valve pulses on both joints,
quantised angles, 20 kPa of pressure noise), then times ``replay`` on it: the noise floor, the start states of its
80 windows fitted in batched Levenberg-Marquardt iterations, and the prediction of every window, each step one
engine batch. Prints every round and the median, the load average of the machine, and the replay's NRMSE over the
noise floor per channel.

    python scripts/bench_replay.py [--rounds 3] [--duration 20]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from hyq_mj.compare.replay import replay
from hyq_mj.compare.synthetic import simulated
from hyq_mj.recordings import noise_floor


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args()
    recording = simulated(excitation="pulses", duration=args.duration, seed=5)
    replay(simulated(excitation="pulses", duration=1.0, seed=0))  # compile and cache the kernels first
    times = []
    rep = None
    for _ in range(args.rounds):
        start = time.perf_counter()
        rep = replay(recording, floor=noise_floor(recording))
        times.append(time.perf_counter() - start)
    floor = rep.observations.floor
    ratios = {n: v / floor.channel(n).nrmse for n, v in rep.nrmse().items()}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"replay of a {args.duration:g} s recording with pressures ({len(recording)} samples, "
          f"{len(rep.windows)} windows of {rep.windows.length} ms, heads of {rep.windows.head} ms), "
          f"{os.cpu_count()} CPUs, load average {load:.1f}")
    print("rounds (s):  " + "  ".join(f"{t:.2f}" for t in times))
    print(f"median      : {statistics.median(times):.2f} s (target < 5 s)")
    print("NRMSE / noise floor: " + ", ".join(f"{n} {v:.2f}" for n, v in ratios.items()))


if __name__ == "__main__":
    main()
