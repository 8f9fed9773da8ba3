"""``python -m hyq_mj.tune``: the paper's design path from the linear model to PID gains (§4.1, §5).

It runs the valve bench (blocked-port Bode diagram with a fitted third-order lag, slow-sine overlap estimate),
compares the linear model with the simulator on small and large command steps at Table 2's operating points, tunes
a PID per joint and point to the step specification (rise 0.3 s, settling 0.5 s, overshoot 10 %), prints the gains
beside Table 2, runs them (and the paper's scaled version of them) on the walking cycle, and draws Fig. 8 on both
models. Figures (PNG) and numbers (tune.json, whose "gains" object ``python -m hyq_mj.run --gains`` reads) go to a
new folder.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
from typing import Callable

import numpy as np
from tqdm import tqdm

from hyq_mj.design import agreement
from hyq_mj.design import points as design
from hyq_mj.figures import tuning as figures_tuning
from hyq_mj.experiments import outputs
from hyq_mj.design import valve_bench
from hyq_mj.control.paper import CLASSIC, FULL_SCALE, SCALE, TABLE_2
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.experiments.tracking import walking
from hyq_mj.design.tuning import Specification, discretise, gains_table, step_metrics, tune

SMALL_TRAVEL = np.radians(15.0)  # rad in 1 s on the linear model: the small step
LARGE_FACTOR = 10.0  # the large step opens the valve this much further
SEED_MAX = 2**32 - 1  # the search's random generator takes seeds in [0, 2**32 - 1]
# the progress bar's share of each stage: roughly its seconds at the default --maxiter
WEIGHTS = {"valve bench": 2, "command steps": 2, "tuning": 12, "walking": 2, "fig8": 2}
TOTAL = WEIGHTS["valve bench"] + WEIGHTS["command steps"] + 6 * WEIGHTS["tuning"] + WEIGHTS["walking"] + WEIGHTS["fig8"]


def _whole(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse type: a whole number in [low, high]."""
    span = f"at least {low}" if high is None else f"in [{low}, {high}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number {span}, got {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be a whole number {span}, got {value}")
        return value

    return parse


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hyq_mj.tune", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("--out", metavar="DIR", help="output folder (must be new or empty; default: a new runs/<timestamp>/)")
    p.add_argument("--maxiter", type=_whole(1), default=40, metavar="N",
                   help="generations of the differential-evolution search per joint and point (default 40)")
    p.add_argument("--seed", type=_whole(0, SEED_MAX), default=0, metavar="S",
                   help=f"seed of the search, 0 to {SEED_MAX} (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _volts(g: PIDGains, factor: float = FULL_SCALE) -> dict[str, list[float]]:
    """Gains on the normalised command as V/rad ... (``factor`` 1 for gains already in volts)."""
    return {k: [float(v * factor) for v in getattr(g, k)] for k in ("kp", "ki", "kd")}


def gain_rows(tuned: tuple[PIDGains, ...]) -> str:
    """Table 2's layout, tuned beside the paper's, V/rad, V/(rad·s), V·s/rad."""
    rows = [f"{'':7}{'':2}{'Kp hip':>9}{'Ki hip':>9}{'Kd hip':>10}{'Kp knee':>10}{'Ki knee':>9}{'Kd knee':>10}"]
    for i, (mine, paper) in enumerate(zip(tuned, TABLE_2)):
        for tag, g in (("tuned", _volts(mine)), ("paper", _volts(paper, 1.0))):
            rows.append(f"{'PID ' + str(i + 1) if tag == 'tuned' else '':7}{tag[0]:2}"
                        f"{g['kp'][0]:9.3f}{g['ki'][0]:9.3f}{g['kd'][0]:10.5f}"
                        f"{g['kp'][1]:10.3f}{g['ki'][1]:9.3f}{g['kd'][1]:10.5f}")
    return "\n".join(rows)


def say(text: str) -> None:
    """Print ``text`` on stdout without tearing the progress bar on stderr."""
    tqdm.write(text, file=sys.stdout)


def tune_points(spec: Specification, seed: int, maxiter: int,
                bar: tqdm) -> tuple[tuple[design.PointDesign, design.PointDesign], ...]:
    """``design.tune_points`` at Table 2's points, one joint at a time so that ``bar`` moves after each search."""
    speeds = design.walking_speeds()
    out = []
    for i, q in enumerate(design.POINTS):
        pair = []
        for joint in (0, 1):
            bar.set_description(f"tuning PID {i + 1} {('hip', 'knee')[joint]}")
            plants = design.design_plants(q, joint, float(speeds[i, joint]))
            tuned = tune(list(plants.flowing), spec=spec, seed=seed, maxiter=maxiter)
            pair.append(design.PointDesign(plants, tuned, step_metrics(discretise(plants.closed), tuned.gains,
                                                                       spec=spec)))
            bar.update(WEIGHTS["tuning"])
        out.append((pair[0], pair[1]))
    return tuple(out)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        run_dir = outputs.make_run_dir(args.out)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    bar = tqdm(total=TOTAL, disable=args.quiet, file=sys.stderr,
               bar_format="{desc:<20}{percentage:3.0f}%|{bar}| {elapsed}<{remaining}")
    try:
        return _work(args, run_dir.path, bar)
    except KeyboardInterrupt:
        bar.close()
        stage = getattr(bar, "desc", "").rstrip(": ") or "the start"
        print(outputs.interrupted(run_dir, f"during {stage}"), file=sys.stderr)
        return 130
    finally:
        bar.close()
        run_dir.remove_if_empty()


def _work(args: argparse.Namespace, out: pathlib.Path, bar: tqdm) -> int:
    """The design path, with ``bar`` moved after each stage; the exit status."""
    start = time.perf_counter()
    doc: dict[str, object] = {}

    bar.set_description("valve bench")
    bench = [valve_bench.frequency_response(amplitude=a) for a in (1.0, 0.5)]
    overlap = valve_bench.pressure_gain()
    figures_tuning.valve_bode(bench, out / "fig7_valve_bode.png")
    bar.update(WEIGHTS["valve bench"])
    doc["valve_bench"] = {"cutoff_hz": {f"±{r.amplitude * 10:.0f} V": r.cutoff for r in bench},
                          "lag_f2_zeta_f1": list(bench[0].lag), "overlap_estimate": list(overlap.overlap)}
    say(f"valve bench, ports blocked: cut-off {bench[0].cutoff:.1f} Hz at ±10 V ({bench[1].cutoff:.1f} Hz at "
              f"±5 V); overlap from the slow sine {overlap.overlap[0]:.3f} / {overlap.overlap[1]:.3f}")

    bar.set_description("command steps")
    small, large = [], []
    for q in design.POINTS:
        for joint in (0, 1):
            c = agreement.step_opening(q, joint, SMALL_TRAVEL)
            small.append(agreement.command_step(q, joint, c))
            large.append(agreement.command_step(q, joint, LARGE_FACTOR * c))
    figures_tuning.command_steps(small, large, out / "command_steps.png")
    bar.update(WEIGHTS["command steps"])
    doc["command_steps"] = [{"point": i // 2 + 1, "joint": ("hip", "knee")[s.joint], "opening": s.opening,
                             "nrmse_small": s.nrmse, "nrmse_large": b.nrmse, "opening_large": b.opening}
                            for i, (s, b) in enumerate(zip(small, large))]
    say("linear against non-linear, 1 s open-loop command steps, NRMSE: " + "; ".join(
        f"PID {d['point']} {d['joint']} {100 * d['nrmse_small']:.1f} % (large {100 * d['nrmse_large']:.0f} %)"
        for d in doc["command_steps"]))

    spec = Specification()
    try:
        designs = tune_points(spec, args.seed, args.maxiter, bar)
    except ValueError as error:  # no gains met the specification within the search
        bar.close()
        print(f"error: {error}", file=sys.stderr)
        return 1
    tuned = gains_table(tuple((h.tuning, k.tuning) for h, k in designs))
    figures_tuning.plant_bode(designs, out / "plant_bode.png")
    figures_tuning.tuned_steps(designs, out / "tuned_steps.png")
    say("\nPID gains tuned on the linear model (t) beside the paper's Table 2 (p); V/rad, V/(rad·s), V·s/rad")
    say(gain_rows(tuned))
    say("\nstep_info on the linear model (extending / retracting opening), spec: rise <= 0.3 s, settling <= 0.5 s,"
          " overshoot <= 10 %")
    doc["tuning"] = []
    for i, pair in enumerate(designs):
        for joint, d in zip(("hip", "knee"), pair):
            m = d.tuning.metrics
            say(f"  PID {i + 1} {joint:4}: openings {d.plants.openings[0]:+.4f}/{d.plants.openings[1]:+.4f}; "
                  + " / ".join(f"rise {x.rise_time:.3f} s, settling {x.settling_time:.3f} s, overshoot "
                               f"{x.overshoot:.1f} %, Ms {x.peak_sensitivity:.2f}" for x in m)
                  + ("; closed valve: unstable" if not np.isfinite(d.closed.rise_time) else
                     f"; closed valve: rise {d.closed.rise_time:.3f} s, settling {d.closed.settling_time:.3f} s"))
            doc["tuning"].append({
                "point": i + 1, "joint": joint, "openings": list(d.plants.openings),
                "gains_volts": {"kp": d.tuning.kp * FULL_SCALE, "ki": d.tuning.ki * FULL_SCALE,
                                "kd": d.tuning.kd * FULL_SCALE},
                "step_info": [{"rise_time": x.rise_time, "settling_time": x.settling_time, "overshoot": x.overshoot,
                               "peak_sensitivity": x.peak_sensitivity} for x in m],
                "meets_spec": all(x.meets(spec) for x in m),
                "closed_valve": {"rise_time": d.closed.rise_time, "settling_time": d.closed.settling_time,
                                 "overshoot": d.closed.overshoot} if np.isfinite(d.closed.rise_time) else "unstable"})
    doc["gains"] = outputs.gains_document(tuned[CLASSIC], tuned)  # python -m hyq_mj.run --gains tune.json

    bar.set_description("walking")
    say("\nwalking cycle on the simulator with the tuned gains, last of 2 cycles, IAE deg·s / ISE deg²·s")
    doc["walking"] = {}
    for label, table in (("as tuned", tuned), ("times the paper's scale factors", tuple(g.scaled(SCALE) for g in tuned))):
        runs = {"pid": walking("pid", pid_gains=table[CLASSIC]),
                "gain_scheduled": walking("gain_scheduled", workspaces=Workspaces.paper(table))}
        doc["walking"][label] = {n: {j: r.metrics[j].as_dict() for j in ("hip", "knee")} for n, r in runs.items()}
        say(f"  {label:32}" + "; ".join(
            f"{n}: hip {r.metrics['hip'].IAE:.2f}/{r.metrics['hip'].ISE:.1f}, knee {r.metrics['knee'].IAE:.2f}/"
            f"{r.metrics['knee'].ISE:.1f}" for n, r in runs.items()))
    bar.update(WEIGHTS["walking"])

    bar.set_description("Fig. 8")
    fig8 = agreement.sine_comparison()
    tail = fig8.time >= fig8.time[-1] - 2.0
    err_nl = np.degrees(np.abs(fig8.reference - fig8.nonlinear)[tail]).max(axis=0)
    err_lin = np.degrees(np.abs(fig8.reference - fig8.linear)[tail]).max(axis=0)
    figures_tuning.sine(fig8, out / "fig8_linear_vs_nonlinear.png")
    doc["fig8"] = {"max_error_deg_last_period": {"nonlinear": err_nl.tolist(), "linear": err_lin.tolist()},
                   "linear_loop_stable": fig8.stable}
    say(f"\nFig. 8 (paper's scaled PID 2, ±10° at 0.5 Hz): max error over the last period, hip/knee: non-linear "
          f"{err_nl[0]:.2f}°/{err_nl[1]:.2f}°, linear {err_lin[0]:.2f}°/{err_lin[1]:.2f}°"
          + ("" if fig8.stable else " (the linear loop is unstable: no damping at the closed valve)"))
    (out / "tune.json").write_text(json.dumps(doc, indent=2) + "\n")
    bar.update(WEIGHTS["fig8"])
    bar.close()
    print(f"wrote {out}/ (tune.json, fig7_valve_bode.png, plant_bode.png, tuned_steps.png, command_steps.png, "
          f"fig8_linear_vs_nonlinear.png) in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
