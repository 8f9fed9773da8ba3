"""Time the diagnosis of synthetic recordings with pressures (issue 11: a 20 s recording in under 60 s on 2 cores).

``python scripts/bench_diagnose.py [--duration 20] [--seeds 1003,1004] [--controller paper|p]`` synthesises each
seed's blind case at the given length under the lab loop (the paper's by default, as the blind benchmark; not
timed), diagnoses it and prints the wall time of every stage, the total, the load average and the verdict. Timings
on a shared machine vary: the load average is printed beside them.
"""

from __future__ import annotations

import argparse
import os
import time

from hyq_mj.blind.cases import case
from hyq_mj.blind.synth import CONTROLLERS, synthesise
from hyq_mj.diagnose.run import diagnose


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--duration", type=float, default=20.0, help="seconds per recording (default 20)")
    p.add_argument("--seeds", default="1003", help="blind cases' seeds, comma-separated (default 1003)")
    p.add_argument("--controller", default="paper", choices=CONTROLLERS,
                   help="the lab loop of the recordings (default paper, as python -m hyq_mj.blind)")
    args = p.parse_args()
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        p.error(f"--seeds must be whole numbers separated by commas, got {args.seeds!r}")
    if not args.duration > 0:
        p.error(f"--duration must be a number of seconds > 0, got {args.duration}")
    for seed in seeds:
        c = case(seed, duration=args.duration, controller=args.controller)
        recording = synthesise(c.synthesis)
        stages: list[tuple[float, str]] = []
        t0 = time.perf_counter()
        d = diagnose(recording, progress=lambda m: stages.append((time.perf_counter() - t0, m)))
        total = time.perf_counter() - t0
        print(f"seed {seed}: {args.duration:g} s {c.synthesis.excitation} recording with pressures, truth "
              f"{', '.join(t.label for t in c.truths) or 'none'}: {d.verdict} "
              f"{', '.join(x.label for x in d.selected.fit.candidates) if d.verdict == 'found' else ''}")
        marks = [t for t, _ in stages] + [total]
        for (t, message), end in zip(stages, marks[1:]):
            print(f"  {end - t:6.1f} s  {message}")
        print(f"  total {total:.1f} s (load average {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
