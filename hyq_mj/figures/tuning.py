"""Figures of the design path (``python -m hyq_mj.tune``): the valve bench's Bode diagram (Fig. 7), the plants' Bode
diagrams, the tuned closed-loop steps, the linear against the non-linear command steps, and Fig. 8 on both models.

Each function saves its figure and returns it (a ``matplotlib.figure.Figure`` on the Agg canvas, no pyplot state,
no backend chosen on import); legends sit outside the plotting areas, off the curves."""

from __future__ import annotations

import pathlib

import control
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hyq_mj.design.agreement import SineComparison, StepComparison
from hyq_mj.control.paper import FULL_SCALE
from hyq_mj.leg.conventions import paper_from_model
from hyq_mj.design.points import PointDesign
from hyq_mj.figures.experiment import new_figure
from hyq_mj.design.tuning import Specification, closed_loop, discretise
from hyq_mj.design.valve_bench import FrequencyResponse

JOINTS = ("hip", "knee")
POINT_NAMES = ("PID 1", "PID 2", "PID 3")
COLLAPSED = 0.1  # |p_L/u| below -20 dB: the spool barely passes the overlap, the first harmonic's phase is noise


def valve_bode(responses: list[FrequencyResponse], path: pathlib.Path) -> Figure:
    """Fig. 7: load pressure over command with the ports blocked, simulated points and the third-order lag fitted to
    them (magnitude and phase together), one colour per amplitude. Points more than 20 dB down are drawn hollow: the
    spool barely passes the overlap there and their phase means little."""
    fig = new_figure(figsize=(7.5, 7))
    mag, phase = fig.subplots(2, 1, sharex=True)
    fine = np.geomspace(1, 100, 300)
    handles = []
    for k, r in enumerate(responses):
        colour, label = f"C{k}", f"±{r.amplitude * 10:.0f} V"
        db = 20 * np.log10(np.abs(r.response))
        deg = np.degrees(np.unwrap(np.angle(r.response)))
        strong = np.abs(r.response) >= COLLAPSED
        for ax, y in ((mag, db), (phase, deg)):
            ax.semilogx(r.frequency[strong], y[strong], "o", color=colour)
            ax.semilogx(r.frequency[~strong], y[~strong], "o", mfc="none", color=colour)
        fitted = r.fitted(fine)
        mag.semilogx(fine, 20 * np.log10(np.abs(fitted)), "--", color=colour)
        phase.semilogx(fine, np.degrees(np.unwrap(np.angle(fitted))), "--", color=colour)
        f2, zeta, f1 = r.lag
        handles += [Line2D([], [], ls="", marker="o", color=colour, label=f"simulated, {label}"),
                    Line2D([], [], ls="--", color=colour,
                           label=f"3rd-order lag fit, {label}: cut-off {r.cutoff:.1f} Hz "
                                 f"({f2:.1f} Hz, ζ {zeta:.2f}; {f1:.0f} Hz)")]
    handles.append(Line2D([], [], ls="", marker="o", mfc="none", color="0.3",
                          label="below −20 dB (spool barely past the overlap)"))
    mag.axhline(-3, color="grey", lw=0.8)
    mag.set_ylabel("|p_L / u|, re its 1 Hz value (dB)")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("frequency (Hz)")
    for ax in (mag, phase):
        ax.grid(alpha=0.3, which="both")
    fig.legend(handles=handles, loc="outside lower center", ncol=1, fontsize=8)
    fig.suptitle("Valve bench, load ports blocked: load pressure over command (paper Fig. 7)")
    fig.savefig(path, dpi=120)
    return fig


def plant_bode(designs: tuple[tuple[PointDesign, PointDesign], ...], path: pathlib.Path) -> Figure:
    """Angle over compensated command of each joint at each point: flowing (extending direction) and closed valve.
    The magnitude is in dB re 1 rad/V, the command counted in volts of the ±10 V valve input."""
    fig = new_figure(figsize=(11, 7.5))
    axes = fig.subplots(2, 2, sharex=True)
    w = np.geomspace(2 * np.pi * 0.1, 2 * np.pi * 100, 600)
    for j in range(2):
        for i, pair in enumerate(designs):
            plants = pair[j].plants
            for plant, style in ((plants.flowing[0], "-"), (plants.closed, ":")):
                resp = control.frequency_response(plant, w).complex / FULL_SCALE  # rad per V
                axes[0, j].semilogx(w / (2 * np.pi), 20 * np.log10(np.abs(resp)), style, color=f"C{i}")
                axes[1, j].semilogx(w / (2 * np.pi), np.degrees(np.unwrap(np.angle(resp))), style, color=f"C{i}")
        axes[0, j].set_title(JOINTS[j])
        axes[0, j].set_ylabel("|θ / u| (dB re 1 rad/V)")
        axes[1, j].set_ylabel("phase of θ / u (deg)")
        axes[1, j].set_xlabel("frequency (Hz)")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3, which="both")
    handles = [Line2D([], [], color=f"C{i}", label=POINT_NAMES[i]) for i in range(len(designs))]
    handles += [Line2D([], [], color="0.3", ls="-", label="valve open at the walk's speed (extending)"),
                Line2D([], [], color="0.3", ls=":", label="valve closed (leg at rest)")]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    fig.suptitle("Linear plants at Table 2's operating points (§4.1): joint angle θ over compensated valve command u")
    fig.savefig(path, dpi=120)
    return fig


def tuned_steps(designs: tuple[tuple[PointDesign, PointDesign], ...], path: pathlib.Path, *,
                spec: Specification = Specification()) -> Figure:
    """Closed-loop unit steps of the tuned PIDs on the linear plants, with the specification's marks, each named in
    the legend: the rise (80 % by ``spec.rise_time``), the settling band (±5 % of the final value, entered for good
    by ``spec.settling_time``) and the overshoot bound."""
    fig = new_figure(figsize=(11, 5))
    axes = fig.subplots(1, 2, sharey=True)
    t = np.arange(0.0, 1.5, 1e-3)
    for j in range(2):
        ax = axes[j]
        for i, pair in enumerate(designs):
            d = pair[j]
            for plant, style in zip(d.plants.flowing, ("-", "--")):
                y = control.step_response(closed_loop(discretise(plant), d.tuning.gains), T=t).outputs
                ax.plot(t, y, style, color=f"C{i}")
        ax.axhspan(0.95, 1.05, color="grey", alpha=0.15)
        ax.axvline(spec.settling_time, color="grey", lw=0.8, ls=":")
        ax.axhline(0.8, color="0.35", lw=0.8)
        ax.axvline(spec.rise_time, color="0.35", lw=0.8)
        ax.axhline(1 + spec.overshoot / 100, color="red", lw=0.8, ls=":")
        ax.set_title(f"{JOINTS[j]}: tuned PID on the linear model")
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.2)
    axes[0].set_ylabel("angle / reference step")
    handles = [Line2D([], [], color=f"C{i}", label=POINT_NAMES[i]) for i in range(len(designs))]
    handles += [Line2D([], [], color="0.3", ls="-", label="extending opening"),
                Line2D([], [], color="0.3", ls="--", label="retracting opening"),
                Line2D([], [], color="0.35", lw=0.8, label=f"rise: 80 % reached by {spec.rise_time:g} s"),
                Patch(fc="grey", alpha=0.15, label="settling band: ±5 % of the final value"),
                Line2D([], [], color="grey", lw=0.8, ls=":",
                       label=f"settling: inside the band from {spec.settling_time:g} s on"),
                Line2D([], [], color="red", lw=0.8, ls=":", label=f"overshoot bound: {spec.overshoot:g} %")]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle("Tuned PIDs on the linear plants against the step specification (§4.1)")
    fig.savefig(path, dpi=120)
    return fig


def command_steps(small: list[StepComparison], large: list[StepComparison], path: pathlib.Path) -> Figure:
    """Open-loop command steps, linear (dashed) against non-linear (solid): small in the top row, large below."""
    fig = new_figure(figsize=(3.2 * len(small), 6.5))
    axes = fig.subplots(2, len(small), squeeze=False)
    for row, steps in enumerate((small, large)):
        for k, s in enumerate(steps):
            ax = axes[row, k]
            ax.plot(s.time, np.degrees(s.nonlinear), label="non-linear")
            ax.plot(s.time, np.degrees(s.linear), "--", label="linear")
            q = paper_from_model(s.q0)
            ax.set_title(f"{JOINTS[s.joint]} at ({q[0] * 180 / np.pi:.0f}°, {q[1] * 180 / np.pi:.0f}°)\n"
                         f"c = {s.opening:+.4f}, NRMSE {100 * s.nrmse:.1f} %", fontsize=8)
            ax.set_xlabel("time (s)", fontsize=8)
            ax.tick_params(labelsize=7)
        axes[row, 0].set_ylabel(("small" if row == 0 else "large") + " step: Δangle (deg)")
    fig.legend(handles=axes[0, 0].get_lines(), loc="outside lower center", ncol=2, fontsize=8)
    fig.savefig(path, dpi=110)
    return fig


def sine(comparison: SineComparison, path: pathlib.Path) -> Figure:
    """Fig. 8: the same PID tracking the sine on the linear model and on the non-linear simulator."""
    fig = new_figure(figsize=(8, 6.5))
    axes = fig.subplots(2, 1, sharex=True)
    ref, nl, lin = (paper_from_model(x) for x in (comparison.reference, comparison.nonlinear, comparison.linear))
    for j in range(2):
        ax = axes[j]
        ax.plot(comparison.time, np.degrees(ref[:, j]), "k", lw=1, label="reference")
        ax.plot(comparison.time, np.degrees(nl[:, j]), label="non-linear simulator")
        ax.plot(comparison.time, np.degrees(lin[:, j]), "--", label="linear model"
                + ("" if comparison.stable else " (unstable loop)"))
        ax.set_ylabel(f"{JOINTS[j]} θ{'_H' if j == 0 else '_K'} (deg)")
        ax.grid(alpha=0.3)
    fig.legend(handles=axes[0].get_lines(), loc="outside lower center", ncol=3, fontsize=9)
    fig.suptitle("Sine tracking, linear against non-linear model (paper Fig. 8)")
    axes[1].set_xlabel("time (s)")
    fig.savefig(path, dpi=120)
    return fig
