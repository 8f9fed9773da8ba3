"""``python -m hyq_mj.tune``: the paper's design path from the linear model to PID gains (§4.1, §5).

It runs the valve bench (blocked-port Bode diagram with a fitted third-order lag, slow-sine overlap estimate),
compares the linear model with the simulator on small and large command steps at Table 2's operating points, tunes
a PID per joint and point to the step specification (rise 0.3 s, settling 0.5 s, overshoot 10 %), prints the gains
beside Table 2, runs them (and the paper's scaled version of them) on the walking cycle, and draws Fig. 8 on both
models. Figures (PNG) and numbers (tune.json) go to a new folder.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from hyq_mj import agreement, design, figures_tuning, outputs, valve_bench
from hyq_mj.control.paper import CLASSIC, FULL_SCALE, SCALE, TABLE_2
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.experiment import walking
from hyq_mj.tuning import Specification, gains_table

SMALL_TRAVEL = np.radians(15.0)  # rad in 1 s on the linear model: the small step
LARGE_FACTOR = 10.0  # the large step opens the valve this much further


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hyq_mj.tune", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("--out", metavar="DIR", help="output folder (must be new or empty; default: a new runs/<timestamp>/)")
    p.add_argument("--maxiter", type=int, default=40, metavar="N",
                   help="generations of the differential-evolution search per joint and point (default 40)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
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


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.maxiter < 1:
        print(f"error: --maxiter must be at least 1, got {args.maxiter}", file=sys.stderr)
        return 2
    try:
        out = outputs.new_run_dir(args.out)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    start = time.perf_counter()
    doc: dict[str, object] = {}

    bench = [valve_bench.frequency_response(amplitude=a) for a in (1.0, 0.5)]
    overlap = valve_bench.pressure_gain()
    figures_tuning.valve_bode(bench, out / "fig7_valve_bode.png")
    doc["valve_bench"] = {"cutoff_hz": {f"±{r.amplitude * 10:.0f} V": r.cutoff for r in bench},
                          "lag_f2_zeta_f1": list(bench[0].lag), "overlap_estimate": list(overlap.overlap)}
    print(f"valve bench, ports blocked: cut-off {bench[0].cutoff:.1f} Hz at ±10 V ({bench[1].cutoff:.1f} Hz at ±5 V);"
          f" overlap from the slow sine {overlap.overlap[0]:.3f} / {overlap.overlap[1]:.3f}")

    small, large = [], []
    for q in design.POINTS:
        for joint in (0, 1):
            c = agreement.step_opening(q, joint, SMALL_TRAVEL)
            small.append(agreement.command_step(q, joint, c))
            large.append(agreement.command_step(q, joint, LARGE_FACTOR * c))
    figures_tuning.command_steps(small, large, out / "command_steps.png")
    doc["command_steps"] = [{"point": i // 2 + 1, "joint": ("hip", "knee")[s.joint], "opening": s.opening,
                             "nrmse_small": s.nrmse, "nrmse_large": b.nrmse, "opening_large": b.opening}
                            for i, (s, b) in enumerate(zip(small, large))]
    print("linear against non-linear, 1 s open-loop command steps, NRMSE: " + "; ".join(
        f"PID {d['point']} {d['joint']} {100 * d['nrmse_small']:.1f} % (large {100 * d['nrmse_large']:.0f} %)"
        for d in doc["command_steps"]))

    spec = Specification()
    try:
        designs = design.tune_points(spec=spec, seed=args.seed, maxiter=args.maxiter)
    except ValueError as error:  # no gains met the specification within the search
        print(f"error: {error}", file=sys.stderr)
        return 1
    tuned = gains_table(tuple((h.tuning, k.tuning) for h, k in designs))
    figures_tuning.plant_bode(designs, out / "plant_bode.png")
    figures_tuning.tuned_steps(designs, out / "tuned_steps.png")
    print("\nPID gains tuned on the linear model (t) beside the paper's Table 2 (p); V/rad, V/(rad·s), V·s/rad")
    print(gain_rows(tuned))
    print("\nstep_info on the linear model (extending / retracting opening), spec: rise <= 0.3 s, settling <= 0.5 s,"
          " overshoot <= 10 %")
    doc["tuning"] = []
    for i, pair in enumerate(designs):
        for joint, d in zip(("hip", "knee"), pair):
            m = d.tuning.metrics
            print(f"  PID {i + 1} {joint:4}: openings {d.plants.openings[0]:+.4f}/{d.plants.openings[1]:+.4f}; "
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
    doc["tuned_table_volts"] = [_volts(g) for g in tuned]

    print("\nwalking cycle on the simulator with the tuned gains, last of 2 cycles, IAE deg·s / ISE deg²·s")
    doc["walking"] = {}
    for label, table in (("as tuned", tuned), ("times the paper's scale factors", tuple(g.scaled(SCALE) for g in tuned))):
        runs = {"pid": walking("pid", pid_gains=table[CLASSIC]),
                "gain_scheduled": walking("gain_scheduled", workspaces=Workspaces.paper(table))}
        doc["walking"][label] = {n: {j: r.metrics[j].as_dict() for j in ("hip", "knee")} for n, r in runs.items()}
        print(f"  {label:32}" + "; ".join(
            f"{n}: hip {r.metrics['hip'].IAE:.2f}/{r.metrics['hip'].ISE:.1f}, knee {r.metrics['knee'].IAE:.2f}/"
            f"{r.metrics['knee'].ISE:.1f}" for n, r in runs.items()))

    fig8 = agreement.sine_comparison()
    tail = fig8.time >= fig8.time[-1] - 2.0
    err_nl = np.degrees(np.abs(fig8.reference - fig8.nonlinear)[tail]).max(axis=0)
    err_lin = np.degrees(np.abs(fig8.reference - fig8.linear)[tail]).max(axis=0)
    figures_tuning.sine(fig8, out / "fig8_linear_vs_nonlinear.png")
    doc["fig8"] = {"max_error_deg_last_period": {"nonlinear": err_nl.tolist(), "linear": err_lin.tolist()},
                   "linear_loop_stable": fig8.stable}
    print(f"\nFig. 8 (paper's scaled PID 2, ±10° at 0.5 Hz): max error over the last period, hip/knee: non-linear "
          f"{err_nl[0]:.2f}°/{err_nl[1]:.2f}°, linear {err_lin[0]:.2f}°/{err_lin[1]:.2f}°"
          + ("" if fig8.stable else " (the linear loop is unstable: no damping at the closed valve)"))
    (out / "tune.json").write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {out}/ (tune.json, fig7_valve_bode.png, plant_bode.png, tuned_steps.png, command_steps.png, "
          f"fig8_linear_vs_nonlinear.png) in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
