"""``python -m hyq_mj.diagnose RECORDING [--out DIR] [--candidates a,b,...]``: name the physics the model lacks."""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

from hyq_mj.diagnose.candidates import NAMES


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m hyq_mj.diagnose", description=__doc__)
    p.add_argument("recording", help="a recording (CSV, NPZ, ROS bag; see hyq_mj.recordings)")
    p.add_argument("--out", help="a new (or empty) folder for diagnosis.json, report.html, model.json "
                                 "(default runs/diagnose-<timestamp>)")
    p.add_argument("--candidates", help=f"comma-separated effects to try (default all: {','.join(NAMES)})")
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
    out = pathlib.Path(args.out) if args.out else pathlib.Path("runs") / time.strftime("diagnose-%Y%m%d-%H%M%S")
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        sys.stderr.write(f"{prog}: error: {out} exists and is not an empty folder; nothing is written over it\n")
        return 2
    from hyq_mj.diagnose.report import write
    from hyq_mj.diagnose.run import Options, diagnose
    from hyq_mj.recordings import load

    try:
        recording = load(args.recording)
    except (ValueError, OSError) as error:
        sys.stderr.write(f"{prog}: error: {' '.join(str(error).split())}\n")
        return 2
    say = None if args.quiet else (lambda m: sys.stderr.write(f"  {m}\n"))
    try:
        result = diagnose(recording, options=Options(names=names), progress=say)
    except ValueError as error:
        sys.stderr.write(f"{prog}: error: {' '.join(str(error).split())}\n")
        return 2
    except KeyboardInterrupt:
        return 130
    out.mkdir(parents=True, exist_ok=True)
    data = write(result, out, source=str(args.recording))
    from hyq_mj.diagnose.report import sentence

    print(f"{data['verdict']}: {sentence(result, data)}")
    print(f"wrote {out / 'diagnosis.json'}, {out / 'report.html'}, {out / 'model.json'} ({data['elapsed_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
