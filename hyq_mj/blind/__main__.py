"""``python -m hyq_mj.blind [--cases N] [--seed S | --seeds LIST] [--kinds K,...] [--out DIR] [--duration T]
[--scheduler ADDRESS] [--workers N] [--angles-only] [--controller p|paper]``:
the blind benchmark.

``--seeds`` runs the cases of a list of seeds and ranges (``1100-1149,2505,2600-2609``) in place of ``--cases``
consecutive ones from ``--seed``: to rerun chosen cases (those of a stored run whose diagnoses a check needs again).

The cases run one after the other in this process by default; with ``--scheduler`` (a running Dask cluster) or
``--workers N`` (an embedded cluster of N processes) each case is one task there (``hyq_mj.sweep.cluster``).

The recordings are made under the paper's loop by default (``--controller paper``: its PID 2 through the inverse
dead band of the valve's overlap, as the lab ran it), on which the thresholds are calibrated (seeds 1100-1149,
2500-2699 and 700-719); ``--controller p`` is the P loop of gain 2 that the benchmark used before (seeds 1000-1099
and 2000-2499, with 500-509 and 600-604). Seeds below 4577 have been looked at (under the paper's loop 2600-2699 were
reported once, then tuned on, each hundred from 2700 to 4099, 4100-4159, 4160-4176, 4177-4226, 4227-4326, 4327-4376
(also at 20 s), 4377-4476 and 4477-4576 reported once); the default ``--seed 4577`` reports on cases no one has seen.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import pathlib
import sys
import time
from typing import TYPE_CHECKING

from hyq_mj._cli import Parser, fail

if TYPE_CHECKING:
    from hyq_mj.blind.cases import Case

CASES = 10
"""The default ``--cases``."""
FIRST_UNSEEN = 4577
"""The default ``--seed``: the first seed no run has reported on (see the module)."""


def main(argv: list[str] | None = None) -> int:
    p = Parser(prog="python -m hyq_mj.blind", description=__doc__)
    p.add_argument("--cases", type=int, help=f"number of cases (default {CASES})")
    p.add_argument("--seed", type=int, help=f"first case's seed (default {FIRST_UNSEEN}: unseen cases of the reported "
                   "range)")
    p.add_argument("--seeds", help="the cases' seeds instead, comma-separated seeds and ranges (1100-1149,2505)")
    p.add_argument("--duration", type=float, default=4.0, help="seconds per recording (default 4)")
    p.add_argument("--kinds", default="one,two,none,outside",
                   help="the kinds of case to draw, comma-separated (default all: one,two,none,outside)")
    p.add_argument("--out", help="a new (or empty) folder for the recordings and results.json")
    p.add_argument("--angles-only", action="store_true",
                   help="record no pressures (a leg with encoders only): the diagnosis runs on the angles alone")
    p.add_argument("--controller", default="paper",
                   help="the lab loop the recordings are made under: paper (default, on which the thresholds are "
                        "calibrated: the paper's PID 2 with the inverse dead band of the valve's overlap) or p (a P "
                        "loop of gain 2, the benchmark's loop before)")
    p.add_argument("--fast", action="store_true",
                   help="fewer fits per diagnosis (two candidates in full, one refit, one pair): for CI")
    p.add_argument("--scheduler", metavar="ADDRESS", help="one task per case on the running Dask scheduler at ADDRESS")
    p.add_argument("--workers", type=int, metavar="N", help="one task per case on an embedded cluster of N worker "
                                                            "processes (0: this process)")
    args = p.parse_args(argv)
    prog = "python -m hyq_mj.blind"
    if args.seeds is not None and (args.cases is not None or args.seed is not None):
        sys.stderr.write(f"{prog}: error: --seeds lists the cases; give it without --cases and --seed\n")
        return 2
    cases = CASES if args.cases is None else args.cases
    first = FIRST_UNSEEN if args.seed is None else args.seed
    if cases < 1 or first < 0 or not (1.0 <= args.duration <= 120.0):
        sys.stderr.write(f"{prog}: error: --cases must be >= 1, --seed >= 0 and --duration within 1...120 s\n")
        return 2
    try:
        seeds = list(range(first, first + cases)) if args.seeds is None else seed_list(args.seeds)
    except ValueError as error:
        sys.stderr.write(f"{prog}: error: {error}\n")
        return 2
    from hyq_mj.blind.cases import KINDS

    kinds = tuple(k.strip() for k in args.kinds.split(",") if k.strip())
    if not kinds or any(k not in KINDS for k in kinds):
        sys.stderr.write(f"{prog}: error: --kinds must be some of {','.join(KINDS)}, got {args.kinds!r}\n")
        return 2
    from hyq_mj.blind.synth import CONTROLLERS

    if args.controller not in CONTROLLERS:
        sys.stderr.write(f"{prog}: error: --controller must be one of {','.join(CONTROLLERS)}, got "
                         f"{args.controller!r}\n")
        return 2
    out = pathlib.Path(args.out) if args.out else None
    if out is not None:
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            sys.stderr.write(f"{prog}: error: {out} exists and is not an empty folder; nothing is written over it\n")
            return 2
    import logging

    from hyq_mj.blind.score import table
    from hyq_mj.blind.synth import write_csv
    from hyq_mj.sweep.cluster import Cluster, ClusterOption
    from hyq_mj.sweep.errors import SweepError, TaskError

    logging.getLogger("distributed").setLevel(logging.ERROR)
    try:
        option = ClusterOption(address=args.scheduler,
                               workers=0 if args.scheduler is None and args.workers is None else args.workers)
    except SweepError as error:
        sys.stderr.write(f"{prog}: error: {error}\n")
        return 2
    jobs = [_Job(seed=s, duration=args.duration, fast=args.fast, kinds=kinds, pressures=not args.angles_only,
                 controller=args.controller) for s in seeds]
    found: dict[int, object] = {}
    t0 = time.perf_counter()

    def done(i: int, result: tuple) -> None:
        o, kind, excitation, recording = result
        found[i] = o
        if out is not None:  # results.json kept up to date, so that an interrupted run leaves what it did
            write_csv(recording, out / f"case{o.seed}.csv")
            (out / "results.json").write_text(json.dumps([found[k].as_dict() for k in sorted(found)], indent=2)
                                              + "\n", encoding="utf-8")
        print(f"case {o.seed} ({kind}, {excitation}): truth {', '.join(o.truth) or 'none'} -> "
              f"{o.verdict} {', '.join(o.found)}; ranking {', '.join(o.ranking[:3])}; "
              f"{o.elapsed_s:.1f} s", flush=True)

    try:
        with Cluster(option) as cluster:  # an unreachable scheduler fails here, before any work
            if out is not None:
                out.mkdir(parents=True, exist_ok=True)
            cluster.run(_one_case, jobs, keys=[f"blind-case-{s}" for s in seeds], on_result=done)
    except SweepError as error:
        return fail(prog, error)
    except TaskError as error:
        return fail(prog, error, 1)
    except KeyboardInterrupt:
        return 130
    outcomes = [found[i] for i in range(len(jobs))]
    print()
    print(table(outcomes))
    print(f"total {time.perf_counter() - t0:.0f} s for {len(outcomes)} cases")
    return 0


def seed_list(text: str) -> list[int]:
    """The seeds of ``--seeds``: comma-separated seeds and inclusive ranges (``"1100-1102,2505"`` is 1100, 1101,
    1102, 2505), in the order given; a seed given twice, a negative one, an empty list or a reversed range is a
    ValueError naming it."""
    seeds: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        low, dash, high = part.partition("-")
        try:
            a = int(low)
            b = int(high) if dash else a
        except ValueError:
            raise ValueError(f"--seeds holds seeds and ranges such as 1100-1149, got {part!r}") from None
        if a < 0 or b < a:
            raise ValueError(f"--seeds: {part!r} is not a seed >= 0 or a range low-high with low <= high")
        seeds.extend(range(a, b + 1))
    repeated = sorted(s for s, n in collections.Counter(seeds).items() if n > 1)
    if repeated:
        raise ValueError(f"--seeds names seed {repeated[0]} more than once")
    return seeds


@dataclasses.dataclass(frozen=True)
class _Job:
    """One case to run (it pickles, for a Dask worker)."""

    seed: int
    duration: float
    fast: bool
    kinds: tuple[str, ...] = ("one", "two", "none", "outside")
    pressures: bool = True
    controller: str = "paper"

    def case(self) -> Case:
        """The job's blind case (its recording without pressures unless ``pressures``, under the lab loop
        ``controller``)."""
        from hyq_mj.blind.cases import case

        c = case(self.seed, duration=self.duration, kinds=self.kinds, controller=self.controller)
        return dataclasses.replace(c, synthesis=dataclasses.replace(c.synthesis, pressures=self.pressures))


def _one_case(job: _Job) -> tuple:
    """Synthesise, diagnose and judge one case: its outcome, kind, excitation and recording."""
    from hyq_mj.blind.cases import alone
    from hyq_mj.blind.score import failed, judge
    from hyq_mj.blind.synth import detectability, synthesise
    from hyq_mj.diagnose.run import Options, diagnose

    options = Options(fit_top=2, refine_top=1, pair_top=1) if job.fast else Options()
    c = job.case()
    recording = synthesise(c.synthesis)
    seen = detectability(c.synthesis) if c.truths else 0.0
    own = {t.label: detectability(alone(c, t)) for t in c.truths} if len(c.truths) > 1 else {}
    t0 = time.perf_counter()
    try:
        outcome = judge(c, diagnose(recording, options=options), detectability=seen, alone=own)
    except Exception as error:  # a diagnosis that fails is a miss the table counts, not the end of the benchmark
        outcome = failed(c, error, time.perf_counter() - t0, detectability=seen, alone=own)
    return outcome, c.kind, c.synthesis.excitation, recording


if __name__ == "__main__":
    raise SystemExit(main())
