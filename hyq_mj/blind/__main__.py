"""``python -m hyq_mj.blind [--cases N] [--seed S] [--out DIR] [--duration T]``: the blind benchmark.

Seeds below 1000 are the tuning range (the thresholds were looked at on them); the default ``--seed 1000`` reports
on cases the thresholds never saw.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    p = _Parser(prog="python -m hyq_mj.blind", description=__doc__)
    p.add_argument("--cases", type=int, default=10, help="number of cases (default 10)")
    p.add_argument("--seed", type=int, default=1000, help="first case's seed (default 1000: the reported range)")
    p.add_argument("--duration", type=float, default=4.0, help="seconds per recording (default 4)")
    p.add_argument("--out", help="a new (or empty) folder for the recordings and results.json")
    p.add_argument("--fast", action="store_true",
                   help="fewer fits per diagnosis (two candidates in full, one refit, one pair): for CI")
    args = p.parse_args(argv)
    prog = "python -m hyq_mj.blind"
    if args.cases < 1 or args.seed < 0 or not (1.0 <= args.duration <= 120.0):
        sys.stderr.write(f"{prog}: error: --cases must be >= 1, --seed >= 0 and --duration within 1...120 s\n")
        return 2
    out = pathlib.Path(args.out) if args.out else None
    if out is not None:
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            sys.stderr.write(f"{prog}: error: {out} exists and is not an empty folder; nothing is written over it\n")
            return 2
        out.mkdir(parents=True, exist_ok=True)
    from hyq_mj.blind.cases import case
    from hyq_mj.blind.score import judge, table
    from hyq_mj.blind.synth import synthesise, write_csv
    from hyq_mj.diagnose.run import Options, diagnose

    options = Options(fit_top=2, refine_top=1, pair_top=1) if args.fast else Options()

    outcomes = []
    t0 = time.perf_counter()
    for seed in range(args.seed, args.seed + args.cases):
        c = case(seed, duration=args.duration)
        recording = synthesise(c.synthesis)
        if out is not None:
            write_csv(recording, out / f"case{seed}.csv")
        o = judge(c, diagnose(recording, options=options))
        outcomes.append(o)
        print(f"case {seed} ({c.kind}, {c.synthesis.excitation}): truth {', '.join(o.truth) or 'none'} -> "
              f"{o.verdict} {', '.join(o.found)}; ranking {', '.join(o.ranking[:3])}; "
              f"{o.elapsed_s:.1f} s", flush=True)
    print()
    print(table(outcomes))
    print(f"total {time.perf_counter() - t0:.0f} s for {len(outcomes)} cases")
    if out is not None:
        (out / "results.json").write_text(json.dumps([o.as_dict() for o in outcomes], indent=2) + "\n",
                                          encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
