"""``python -m hyq_mj.diagnose RECORDING [--out DIR] [--candidates a,b,...]``: name the physics the model lacks.

``python -m hyq_mj.diagnose DIR/*.csv [--scheduler ADDRESS] [--workers N]``: a campaign, one Dask task per recording
(an embedded cluster by default, a running one by address, this process with ``--workers 0``): one report folder per
recording under --out and the summary ``campaign.json`` and ``campaign.csv`` (``hyq_mj.diagnose.campaign``).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

from hyq_mj._cli import Parser, fail
from hyq_mj.diagnose.candidates import NAMES


def _parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m hyq_mj.diagnose", description=__doc__)
    p.add_argument("recording", nargs="+", help="a recording (CSV, NPZ, ROS bag; see hyq_mj.recordings), or several "
                                                "(or a glob) for a campaign")
    p.add_argument("--out", help="a new (or empty) folder for diagnosis.json, report.html, model.json "
                                 "(default runs/diagnose-<timestamp>)")
    p.add_argument("--candidates", help=f"comma-separated effects to try (default all: {','.join(NAMES)})")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a campaign on the running Dask scheduler at ADDRESS, e.g. "
                                                          "tcp://host:8786")
    p.add_argument("--workers", type=int, metavar="N", help="a campaign on an embedded cluster of N worker processes "
                                                            "(default one per CPU); 0 runs it in this process")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    prog = "python -m hyq_mj.diagnose"
    names = None
    if args.candidates is not None:
        names = tuple(n.strip() for n in args.candidates.split(",") if n.strip())
        unknown = [n for n in names if n not in NAMES]
        if not names or unknown:
            what = f"unknown candidate {unknown[0]!r}" if unknown else "--candidates is empty"
            sys.stderr.write(f"{prog}: error: {what} (known: {', '.join(NAMES)})\n")
            return 2
    campaign = (len(args.recording) > 1 or args.scheduler is not None or args.workers is not None
                or any(c in args.recording[0] for c in "*?["))
    stamp = "campaign" if campaign else "diagnose"
    out = pathlib.Path(args.out) if args.out else pathlib.Path("runs") / time.strftime(f"{stamp}-%Y%m%d-%H%M%S")
    if campaign:
        return _campaign(args, out, names, prog)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        sys.stderr.write(f"{prog}: error: {out} exists and is not an empty folder; nothing is written over it\n")
        return 2
    from hyq_mj.diagnose.report import write
    from hyq_mj.diagnose.run import Options, diagnose
    from hyq_mj.recordings import load

    try:
        recording = load(args.recording[0])
    except (ValueError, OSError) as error:
        return fail(prog, error)
    say = None if args.quiet else (lambda m: sys.stderr.write(f"  {m}\n"))
    try:
        result = diagnose(recording, options=Options(names=names), progress=say)
    except ValueError as error:
        return fail(prog, error)
    except KeyboardInterrupt:
        return 130
    out.mkdir(parents=True, exist_ok=True)
    data = write(result, out, source=str(args.recording[0]))
    from hyq_mj.diagnose.report import sentence

    print(f"{data['verdict']}: {sentence(result, data)}")
    print(f"wrote {out / 'diagnosis.json'}, {out / 'report.html'}, {out / 'model.json'} ({data['elapsed_s']:.1f} s)")
    return 0


def _campaign(args: argparse.Namespace, out: pathlib.Path, names: tuple[str, ...] | None, prog: str) -> int:
    import logging

    from hyq_mj.diagnose.campaign import run
    from hyq_mj.sweep.cluster import ClusterOption
    from hyq_mj.sweep.errors import SweepError, TaskError

    logging.getLogger("distributed").setLevel(logging.ERROR)
    say = None if args.quiet else (lambda m: sys.stderr.write(f"  {m}\n"))
    try:
        option = ClusterOption(address=args.scheduler, workers=args.workers)
        result = run(args.recording, out, option=option, names=names, progress=say)
    except SweepError as error:
        return fail(prog, error)
    except TaskError as error:
        return fail(prog, error, 1)
    except KeyboardInterrupt:
        return 130
    verdicts: dict[str, int] = {}
    for row in result.rows:
        verdicts[row["verdict"]] = verdicts.get(row["verdict"], 0) + 1
    print(f"{len(result.rows)} recordings: " + ", ".join(f"{n} {v}" for v, n in sorted(verdicts.items())))
    print(f"wrote {out / 'campaign.json'}, {out / 'campaign.csv'} and a folder per recording, on {result.where} "
          f"({result.wall:.1f} s)")
    return 1 if result.failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
