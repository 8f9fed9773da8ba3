"""``python -m hyq_mj.run``: the paper's experiment on the simulator.

The leg, fixed to the table, tracks the walking cycle of Fig. 5 under the classic digital PID (Table 2's PID 2) and
under position-based gain scheduling (Table 2's three rows), both with the paper's scale factors 0.30 (hip) and 0.80
(knee) and overlap compensation. It prints IE, IAE and ISE over one period beside the paper's Table 3 and writes
metrics.json, the figures (Fig. 5, Fig. 8's simulated sine tracking, Fig. 9) and the time series of every run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from tqdm import tqdm

from hyq_mj import figures, outputs, render
from hyq_mj.control.paper import TABLE_3
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.conventions import paper_from_model
from hyq_mj.experiment import CONTROLLERS, JOINTS, Run, sine_tracking, walking
from hyq_mj.trajectory import CycloidGait

LABELS = {"pid": "PID", "gain_scheduled": "PID with gain scheduling"}


def _cycles(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number of walking cycles, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hyq_mj.run", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("--out", metavar="DIR", help="output folder (must be new or empty; default: a new runs/<timestamp>/)")
    p.add_argument("--cycles", type=_cycles, default=2, metavar="N",
                   help="walking cycles per controller, 2 s each; the metrics cover the last one (default 2)")
    p.add_argument("--controller", choices=("pid", "gs", "both"), default="both",
                   help="classic PID, gain scheduling, or both (default both)")
    p.add_argument("--scene", choices=("fixed", "slider"), default="fixed",
                   help="leg on the table (the paper's experiment, default) or on the slider with foot contact")
    p.add_argument("--gains", metavar="FILE.json",
                   help='gains of your own, in V/rad, V/(rad·s), V·s/rad as applied: {"pid": {"kp": [hip, knee], '
                        '"ki": [..], "kd": [..]}, "gain_scheduled": [three such, PID 1 to PID 3]}')
    p.add_argument("--video", metavar="FILE", help="also render the last run (gain scheduling if it ran) to a new "
                   "FILE.mp4 (H.264) or FILE.gif, headless through EGL when there is no display")
    p.add_argument("--fps", type=int, choices=(30, 60), default=30, help="video frame rate (default 30)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def table(runs: dict[str, Run]) -> str:
    """The Table 3 layout: per controller and joint, the simulated value beside the paper's."""
    names = [n for n in CONTROLLERS if n in runs]
    head1 = f"{'':6}" + "".join(f"{LABELS[n]:^44}" for n in names)
    head2 = f"{'':6}" + "".join(f"{joint:^22}" for n in names for joint in JOINTS)
    head3 = f"{'':6}" + "".join(f"{'sim':>11}{'paper':>11}" for n in names for joint in JOINTS)
    rows = [head1, head2, head3]
    for key in ("IE", "IAE", "ISE", "RMS", "max"):
        cells = []
        for n in names:
            for joint in JOINTS:
                sim = getattr(runs[n].metrics[joint], key)
                paper = TABLE_3[n][joint].get(key)
                cells.append(f"{sim:11.2f}" + (f"{paper:11.2f}" if paper is not None else f"{'—':>11}"))
        rows.append(f"{key:6}" + "".join(cells))
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        custom = outputs.read_gains(args.gains) if args.gains else {}
        video = render.check_video_path(args.video) if args.video else None
        out = outputs.new_run_dir(args.out)
    except ValueError as error:  # OutputError included
        print(f"error: {error}", file=sys.stderr)
        return 2
    gait = CycloidGait()
    wanted = {"pid": ["pid"], "gs": ["gain_scheduled"], "both": ["pid", "gain_scheduled"]}[args.controller]
    workspaces = Workspaces.paper(custom.get("gain_scheduled"))
    steps = int(round(args.cycles * gait.period * 1000)) * len(wanted)
    start = time.perf_counter()
    runs: dict[str, Run] = {}
    with tqdm(total=steps, unit="ms", desc="simulating", disable=args.quiet, file=sys.stderr) as bar:
        for name in wanted:
            runs[name] = walking(name, gait=gait, cycles=args.cycles, scene=args.scene, pid_gains=custom.get("pid"),
                                 workspaces=workspaces, progress=bar.update)
    sine = sine_tracking(scene=args.scene, gains=custom.get("pid"))
    wall = time.perf_counter() - start

    # the borders each joint switches at, paper convention, deg (with a shared selector: the selector's borders)
    chooser = [j if workspaces.selector is None else workspaces.selector for j in range(2)]
    borders = {joint: [float(np.degrees(paper_from_model(np.array([b, b]))[chooser[j]]))
                       for b in workspaces.borders[chooser[j]]] for j, joint in enumerate(JOINTS)}
    doc = outputs.metrics_document(runs, borders)
    doc["paper_table_3"] = {n: TABLE_3[n] for n in runs}
    doc["setup"] = {"scene": args.scene, "cycles": args.cycles, "gains": "custom" if custom else "paper"}
    (out / "metrics.json").write_text(json.dumps(doc, indent=2) + "\n")
    for name, run in runs.items():
        outputs.write_csv(run, out / f"{name}.csv")
    outputs.write_csv(sine, out / "sine.csv")
    figures.walking_cycle(gait, workspaces, out / "fig5_walking_cycle.png")
    figures.sine(sine, out / "fig8_sine_tracking.png")
    if len(runs) == 2:
        figures.comparison(runs["pid"], runs["gain_scheduled"], out / "fig9_pid_vs_gain_scheduling.png")

    print(f"Walking cycle, {args.scene} scene, {args.cycles} cycle(s) of {gait.period:.0f} s per controller; "
          f"criteria over the last period, deg, deg·s, deg²·s (paper Table 3 beside)")
    print(table(runs))
    if "gain_scheduled" in runs:
        s = doc["switches_per_cycle"]
        by = "" if workspaces.selector is None else f" (both joints on the {JOINTS[workspaces.selector]} angle)"
        print(f"gain switches in the last cycle{by}: " + "; ".join(
            f"{joint} " + ", ".join(f"{count} at {border}" for border, count in s[joint].items()) for joint in JOINTS))
    print("valve direction reversals per cycle: " + "; ".join(
        f"{LABELS[n]}: hip {r['hip']}, knee {r['knee']}" for n, r in doc["valve_reversals_per_cycle"].items()))
    if args.cycles == 1:
        print("note: with --cycles 1 the metrics include the start-up transient; the paper's figures use a later period")
    print(f"wrote {out}/ (metrics.json, CSV time series, figures); the simulations took {wall:.1f} s")
    if video is not None:
        last = runs[wanted[-1]]
        frames = render.frames_of(args.scene, last.time, last.qpos, last.force, fps=args.fps)
        written = render.write_video(frames, video, args.fps)
        print(f"wrote {written} ({LABELS[last.controller]}, {args.fps} fps, cylinders coloured by force)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
