"""``python -m hyq_mj.compare RECORDING [--out DIR] [--columns SIDECAR.json] [--window S]``: replay a recording in
the simulator and write where the two part (``comparison.json``, ``report.html``)."""

from __future__ import annotations

import argparse
import datetime
import math
import pathlib
import sys
import time
from typing import Sequence

from tqdm import tqdm

from hyq_mj import _validate

LONG = 10.0  # s: recordings at least this long get a progress bar


class CompareError(ValueError):
    """A bad input, said in one line."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m hyq_mj.compare",
        description="Replay a recording of the leg in the simulator (multiple shooting: every window re-started "
                    "from a fitted state) and locate where and in which equation the two part, against the "
                    "recording's noise floor. Writes comparison.json and report.html.")
    parser.add_argument("recording", help="a CSV, NPZ, ROS 1 bag or ROS 2 bag folder (hyq_mj.recordings.load)")
    parser.add_argument("--out", help="a new or empty folder (default comparisons/<timestamp>/)")
    parser.add_argument("--columns", metavar="SIDECAR.json",
                        help="a column and unit map (the sidecar's JSON form), instead of <recording>.json")
    parser.add_argument("--window", type=float, default=None, metavar="S",
                        help="evaluated length of each replay window, s (default 0.25)")
    parser.add_argument("--head", type=float, default=None, metavar="S",
                        help="samples each window's start state is fitted to, s (default 0.2)")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return parser


def _out_dir(out: str | None) -> pathlib.Path:
    if out is None:
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
        path = pathlib.Path("comparisons") / stamp
    else:
        path = pathlib.Path(out)
    if path.exists() and not path.is_dir():
        raise CompareError(f"--out {path}: exists and is not a folder")
    if path.is_dir() and any(path.iterdir()):
        raise CompareError(f"--out {path}: the folder exists and is not empty; nothing is written over it (give a "
                           "new or empty folder)")
    return path


def _columns(path: str | None) -> dict | None:
    if path is None:
        return None
    file = pathlib.Path(path)
    try:
        data = _validate.read_json(file)
    except ValueError as error:
        raise CompareError(f"--columns {file}: {error}") from None
    if not isinstance(data, dict):
        raise CompareError(f"--columns {file}: expected a JSON object (the sidecar's form), got "
                           f"{type(data).__name__}")
    return data


def _seconds(value: float | None, name: str, lowest: float) -> float | None:
    if value is None:
        return None
    if not (math.isfinite(value) and value >= lowest):
        raise CompareError(f"--{name} must be a number of seconds >= {lowest:g}, got {value!r}")
    return value


def run(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit status (2 for bad input, with a one-line message on stderr)."""
    args = _parser().parse_args(argv)
    try:
        window = _seconds(args.window, "window", 0.01)
        head = _seconds(args.head, "head", 0.0)
        out = _out_dir(args.out)
        columns = _columns(args.columns)
        return _compare(args.recording, out, columns, window, head, args.quiet)
    except CompareError as error:
        print(f"python -m hyq_mj.compare: error: {error}", file=sys.stderr)
        return 2


def _compare(path: str, out: pathlib.Path, columns: dict | None, window: float | None, head: float | None,
             quiet: bool) -> int:
    from hyq_mj.compare import report  # noqa: PLC0415 (the heavy imports after the arguments are checked)
    from hyq_mj.compare.estimate import SCHEDULE, REFINE  # noqa: PLC0415
    from hyq_mj.compare.locate import locate  # noqa: PLC0415
    from hyq_mj.compare.replay import HEAD, WINDOW, closed_loop_replay, free_run, replay  # noqa: PLC0415
    from hyq_mj.engine.blowup import BlowUpError  # noqa: PLC0415
    from hyq_mj.engine.effects.base import EffectError  # noqa: PLC0415
    from hyq_mj.recordings import load, noise_floor  # noqa: PLC0415

    started = time.perf_counter()
    try:
        recording = load(path, columns=columns)
    except ValueError as error:
        raise CompareError(str(error)) from None
    window = WINDOW if window is None else window
    head = HEAD if head is None else head
    if recording.duration < window + head:
        raise CompareError(f"{path}: {recording.duration:.3f} s is shorter than one window and its head "
                           f"({window + head:g} s)")
    steps = len(SCHEDULE) + REFINE + 1 + 2 + 5
    bar = tqdm(total=steps, desc="compare", unit="step", disable=quiet or recording.duration < LONG,
               file=sys.stderr)
    try:
        floor = noise_floor(recording)
        rep = replay(recording, window=window, head=head, floor=floor, progress=bar.update)
        bar.n = len(SCHEDULE) + REFINE + 1
        bar.refresh()
        location = locate(rep)
        bar.update(1)
        baselines = {"free run": free_run(recording, floor=floor, start=rep.starts.x[0])}
        try:
            baselines["closed loop"] = closed_loop_replay(recording, floor=floor, start=rep.starts.x[0])
        except ValueError:
            pass  # no controller or references recorded: no closed-loop replay
        bar.update(1)
        out.mkdir(parents=True, exist_ok=True)
        json_path, html_path = report.write(location, out, baselines, progress=bar.update)
    except (BlowUpError, EffectError) as error:
        raise CompareError(f"{path}: {error}") from None
    finally:
        bar.close()
    if not quiet:
        ratio = {n: location.nrmse[n] / location.floor_nrmse[n] for n in location.nrmse
                 if location.floor_nrmse[n] > 0}
        worst = max(ratio, key=ratio.get)
        print(f"{len(recording)} samples, {len(rep.windows)} windows; replay NRMSE / noise floor "
              + ", ".join(f"{n} {v:.2f}" for n, v in ratio.items()) + f" (worst {worst})")
        print(f"{len(location.flagged)} of {len(rep.windows)} windows flagged")
        for finding in location.findings:
            print(f"- {finding.text}")
        print(f"wrote {json_path} and {html_path} in {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(run())
