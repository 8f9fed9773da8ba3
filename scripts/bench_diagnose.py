"""Time the diagnosis of synthetic recordings with pressures (issue 11: a 20 s recording in under 60 s on 2 cores).

``python scripts/bench_diagnose.py [--duration 20] [--seeds 1003,1004] [--controller paper|p] [--serial]``
synthesises each seed's blind case at the given length under the lab loop (the paper's by default, as the blind
benchmark; not timed), diagnoses it and prints the wall time of every stage, the total, the load average and the
verdict. With ``--serial`` each recording is diagnosed again right after with ``Options(batched=False)`` (every fit
and start-state fit alone, one after another: the plain reference), and the two times, their ratio and whether the
diagnoses are identical are printed. Timings on a shared machine vary: the load average is printed beside them.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from hyq_mj.blind.cases import case
from hyq_mj.blind.synth import CONTROLLERS, synthesise
from hyq_mj.diagnose.run import Diagnosis, Options, diagnose


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--duration", type=float, default=20.0, help="seconds per recording (default 20)")
    p.add_argument("--seeds", default="1003", help="blind cases' seeds, comma-separated (default 1003)")
    p.add_argument("--controller", default="paper", choices=CONTROLLERS,
                   help="the lab loop of the recordings (default paper, as python -m hyq_mj.blind)")
    p.add_argument("--serial", action="store_true",
                   help="also diagnose each recording with every fit alone (Options(batched=False)) and compare")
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
        d, total = _timed(recording)
        print(f"seed {seed}: {args.duration:g} s {c.synthesis.excitation} recording with pressures, truth "
              f"{', '.join(t.label for t in c.truths) or 'none'}: {d.verdict} "
              f"{', '.join(x.label for x in d.selected.fit.candidates) if d.verdict == 'found' else ''}")
        print(f"  total {total:.1f} s (load average {os.getloadavg()[0]:.1f})")
        if args.serial:
            plain, alone = _timed(recording, Options(batched=False), quiet=True)
            print(f"  serial reference {alone:.1f} s (load average {os.getloadavg()[0]:.1f}): batched/serial "
                  f"{total / alone:.2f}; diagnoses {'identical' if _same(d, plain) else 'DIFFER'}")


def _timed(recording, options: Options = Options(), *, quiet: bool = False) -> tuple[Diagnosis, float]:
    """The diagnosis and its wall time, s; each stage's time printed unless ``quiet``."""
    stages: list[tuple[float, str]] = []
    t0 = time.perf_counter()
    d = diagnose(recording, options=options, progress=lambda m: stages.append((time.perf_counter() - t0, m)))
    total = time.perf_counter() - t0
    if not quiet:
        marks = [t for t, _ in stages] + [total]
        for (t, message), end in zip(stages, marks[1:]):
            print(f"  {end - t:6.1f} s  {message}")
    return d, total


def _same(a: Diagnosis, b: Diagnosis) -> bool:
    """Whether two diagnoses agree exactly: verdict, every score, fitted value and std, every pair, the predictions."""
    sa, sb = a.ranking + a.pairs, b.ranking + b.pairs
    if a.verdict != b.verdict or len(sa) != len(sb):
        return False
    for x, y in zip(sa, sb):
        if (x.fit.label, x.before, x.after) != (y.fit.label, y.before, y.after):
            return False
        arrays = list(zip(x.fit.values, y.fit.values)) + list(zip(x.fit.std, y.fit.std))
        if not all(np.array_equal(u, v, equal_nan=True) for u, v in arrays):
            return False
    return np.array_equal(a.predicted, b.predicted, equal_nan=True)


if __name__ == "__main__":
    main()
