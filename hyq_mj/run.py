"""``python -m hyq_mj.run``: the paper's experiment on the simulator.

The leg, on the table as in the paper or on the vertical slider (--scene), tracks the walking cycle of Fig. 5 under
the classic digital PID (Table 2's PID 2) and under position-based gain scheduling (Table 2's three rows), both with
the paper's scale factors 0.30 (hip) and 0.80 (knee) and overlap compensation. It prints IE, IAE and ISE over one
period beside the paper's Table 3 and writes metrics.json, the figures (Fig. 5, Fig. 8's simulated sine tracking,
Fig. 9) and the time series of every run. Every option is checked before the work starts; Ctrl-C stops it with exit
status 130 and says what was kept.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import numpy as np
from tqdm import tqdm

from hyq_mj.figures import experiment as figures
from hyq_mj.experiments import outputs
from hyq_mj.figures import video as render
from hyq_mj.control.paper import TABLE_3
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.leg.conventions import paper_from_model
from hyq_mj.experiments.tracking import CONTROLLERS, JOINTS, Run, sine_tracking, walking
from hyq_mj.experiments.gait import CycloidGait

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
    painter = None
    try:  # every check before any work: the gains, the video's name and rate, the renderer, the output folder
        custom = outputs.read_gains(args.gains) if args.gains else {}
        video = render.video_target(args.video, args.fps, names=("--video", "--fps")) if args.video else None
        painter = render.open_painter(args.scene) if video is not None else None
        run_dir = outputs.make_run_dir(args.out)
    except ValueError as error:  # OutputError and RenderError included
        if painter is not None:
            painter.close()
        print(f"error: {error}", file=sys.stderr)
        return 2
    stage = "during the simulations"
    try:
        gait = CycloidGait()
        wanted = {"pid": ["pid"], "gs": ["gain_scheduled"], "both": ["pid", "gain_scheduled"]}[args.controller]
        workspaces = Workspaces.paper(custom.get("gain_scheduled"))
        runs, sine, wall = _simulate(args, custom, gait, workspaces, wanted)
        stage = f"while writing {run_dir.path}/"
        doc = _write(args, custom, gait, workspaces, runs, sine, run_dir.path)
        _report(args, gait, workspaces, runs, doc, run_dir.path, wall)
        if video is not None and painter is not None:
            stage = f"while rendering {video}"
            last = runs[wanted[-1]]
            written = _render(painter, last, video, args.fps, quiet=args.quiet)
            print(f"wrote {written} ({LABELS[last.controller]}, {args.fps} fps, cylinders coloured by force)")
    except KeyboardInterrupt:
        message = outputs.interrupted(run_dir, stage)
        if stage.startswith("while rendering") and video is not None and video.exists():
            video.unlink()  # an unfinished video is of no use
            message += f"; removed the unfinished {video}"
        print(message, file=sys.stderr)
        return 130
    finally:
        if painter is not None:
            painter.close()
        run_dir.remove_if_empty()  # whatever stopped the run, no empty folder of ours stays behind
    return 0


def _simulate(args: argparse.Namespace, custom: dict[str, object], gait: CycloidGait, workspaces: Workspaces,
              wanted: list[str]) -> tuple[dict[str, Run], Run, float]:
    """The walks of the controllers asked for and the sine tracking; the wall time they took, s."""
    steps = int(round(args.cycles * gait.period * 1000)) * len(wanted)
    start = time.perf_counter()
    runs: dict[str, Run] = {}
    with tqdm(total=steps, unit="ms", desc="simulating", disable=args.quiet, file=sys.stderr) as bar:
        for name in wanted:
            runs[name] = walking(name, gait=gait, cycles=args.cycles, scene=args.scene, pid_gains=custom.get("pid"),
                                 workspaces=workspaces, progress=bar.update)
    sine = sine_tracking(scene=args.scene, gains=custom.get("pid"))
    return runs, sine, time.perf_counter() - start


def _write(args: argparse.Namespace, custom: dict[str, object], gait: CycloidGait, workspaces: Workspaces,
           runs: dict[str, Run], sine: Run, out: pathlib.Path) -> dict:
    """metrics.json, the CSV time series and the figures; returns the metrics document."""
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
    return doc


def _report(args: argparse.Namespace, gait: CycloidGait, workspaces: Workspaces, runs: dict[str, Run], doc: dict,
            out: pathlib.Path, wall: float) -> None:
    """The table, the switches and reversals, and where the files went."""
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


def _render(painter: render.Painter, run: Run, video: pathlib.Path, fps: int, *, quiet: bool) -> pathlib.Path:
    """The video of ``run``, with a progress bar over its frames (on stderr, none when ``quiet``)."""
    count = len(render.frame_times(run.time, fps))
    frames = render.paint(painter, run.time, run.qpos, run.force, fps=fps)
    with tqdm(frames, total=count, unit="frame", desc="rendering", disable=quiet, file=sys.stderr) as bar:
        return render.write_video(bar, video, fps)


if __name__ == "__main__":
    raise SystemExit(main())
