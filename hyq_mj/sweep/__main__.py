"""``python -m hyq_mj.sweep SPEC.json [--out DIR] [--scheduler ADDRESS] [--workers N] [--chunk N] [--resume]``

Runs a sweep's rows (a grid or random design over parameters, effects, gains, controllers and scenes; spec format in
``hyq_mj.sweep.spec``) in chunks of the batched engine on Dask: an embedded cluster of N worker processes on
127.0.0.1 by default, a running cluster with --scheduler, this process alone with --workers 0. Each finished chunk
is written into the output folder at once; Ctrl-C keeps them and --resume goes on from there. Writes
results.parquet, results.csv, results.json (spec, versions, units) and summary.png. The spec, the folder and the
scheduler are checked before any work starts; a mistake is one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import logging
import sys
from typing import Callable

from hyq_mj.sweep.cluster import ClusterOption
from hyq_mj.sweep.errors import SweepError, TaskError
from hyq_mj.sweep.runner import Interrupted, sweep
from hyq_mj.sweep.spec import load


def _count(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        return value

    return parse


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hyq_mj.sweep", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("spec", metavar="SPEC.json", help="the sweep (see hyq_mj/sweep/spec.py and examples/)")
    p.add_argument("--out", metavar="DIR", help="output folder: new or empty (default a new sweeps/<timestamp>/), or "
                   "with --resume the folder of the sweep to go on with")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786 (default: "
                   "an embedded cluster)")
    p.add_argument("--workers", type=_count(0), metavar="N", help="worker processes of the embedded cluster (default "
                   "one per CPU); 0 runs the chunks in this process, without Dask")
    p.add_argument("--chunk", type=_count(1), metavar="N", help="rows per task (default from the rows and workers)")
    p.add_argument("--resume", action="store_true", help="go on with the sweep in --out: run only the chunks it lacks")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.getLogger("distributed").setLevel(logging.ERROR)  # a worker's death is reported here, in one line
    try:
        spec = load(args.spec)
        address = args.scheduler if args.scheduler is not None else spec.scheduler
        workers = args.workers if args.workers is not None else (None if address else spec.workers)
        option = ClusterOption(address=address, workers=workers)
        outcome = sweep(spec, out=args.out, cluster=option, chunk=args.chunk, resume=args.resume,
                        progress=not args.quiet)
    except SweepError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except TaskError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except Interrupted as stop:
        print(f"interrupted: {stop.written} of {stop.chunks} chunks are kept in {stop.folder}/; "
              f"go on with: python -m hyq_mj.sweep {args.spec} --out {stop.folder} --resume", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("interrupted before any task ran: nothing was written", file=sys.stderr)
        return 130
    rows = len(outcome.table)
    failed = int((outcome.table["error"] != "").sum())
    reused = outcome.chunks - len(outcome.computed)
    print(f"wrote {outcome.folder}/ (results.parquet, results.csv, results.json, summary.png): {rows} rows in "
          f"{outcome.chunks} chunks, {len(outcome.computed)} run now on {outcome.where}"
          + (f", {reused} from before" if reused else "") + f", in {outcome.wall:.1f} s"
          + (f"; {failed} rows blew up (see their error column)" if failed else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
