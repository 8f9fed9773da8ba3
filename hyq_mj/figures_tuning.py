"""Figures of the design path (``python -m hyq_mj.tune``): the valve bench's Bode diagram (Fig. 7), the plants' Bode
diagrams, the tuned closed-loop steps, the linear against the non-linear command steps, and Fig. 8 on both models."""

from __future__ import annotations

import pathlib

import control
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from hyq_mj.agreement import SineComparison, StepComparison  # noqa: E402
from hyq_mj.conventions import paper_from_model  # noqa: E402
from hyq_mj.design import PointDesign  # noqa: E402
from hyq_mj.tuning import closed_loop, discretise  # noqa: E402
from hyq_mj.valve_bench import FrequencyResponse  # noqa: E402

JOINTS = ("hip", "knee")
POINT_NAMES = ("PID 1", "PID 2", "PID 3")


def valve_bode(responses: list[FrequencyResponse], path: pathlib.Path) -> None:
    """Fig. 7: load pressure over command with the ports blocked, measured points and the fitted third-order lag."""
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    fine = np.geomspace(1, 100, 300)
    for r in responses:
        label = f"±{r.amplitude * 10:.0f} V"
        mag.semilogx(r.frequency, 20 * np.log10(np.abs(r.response)), "o", label=f"simulated, {label}")
        mag.semilogx(fine, 20 * np.log10(np.abs(r.fitted(fine))), "--", label=f"3rd-order lag, cut-off {r.cutoff:.1f} Hz")
        phase.semilogx(r.frequency, np.degrees(np.unwrap(np.angle(r.response))), "o")
        phase.semilogx(fine, np.degrees(np.unwrap(np.angle(r.fitted(fine)))), "--")
    mag.axhline(-3, color="grey", lw=0.8)
    mag.set_ylabel("|p_L / u| (dB)")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("frequency (Hz)")
    mag.legend(fontsize=8)
    mag.set_title("Valve bench, load ports blocked (paper Fig. 7)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plant_bode(designs: tuple[tuple[PointDesign, PointDesign], ...], path: pathlib.Path) -> None:
    """Angle over compensated command of each joint at each point: flowing (both directions) and closed valve."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    w = np.geomspace(2 * np.pi * 0.1, 2 * np.pi * 100, 600)
    for j in range(2):
        for i, pair in enumerate(designs):
            plants = pair[j].plants
            for plant, style, tag in ((plants.flowing[0], "-", "extending"), (plants.closed, ":", "closed valve")):
                resp = control.frequency_response(plant, w)
                axes[0, j].semilogx(w / (2 * np.pi), 20 * np.log10(np.abs(resp.complex)), style, color=f"C{i}",
                                    label=f"{POINT_NAMES[i]}, {tag}")
                axes[1, j].semilogx(w / (2 * np.pi), np.degrees(np.unwrap(np.angle(resp.complex))), style, color=f"C{i}")
        axes[0, j].set_title(f"{JOINTS[j]}: angle / compensated command")
        axes[0, j].set_ylabel("magnitude (dB rad)")
        axes[1, j].set_ylabel("phase (deg)")
        axes[1, j].set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def tuned_steps(designs: tuple[tuple[PointDesign, PointDesign], ...], path: pathlib.Path) -> None:
    """Closed-loop unit steps of the tuned PIDs on the linear plants, with the specification's marks."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    t = np.arange(0.0, 1.5, 1e-3)
    for j in range(2):
        ax = axes[j]
        for i, pair in enumerate(designs):
            d = pair[j]
            for plant, style, tag in zip(d.plants.flowing, ("-", "--"), ("extending", "retracting")):
                y = control.step_response(closed_loop(discretise(plant), d.tuning.gains), T=t).outputs
                ax.plot(t, y, style, color=f"C{i}", label=f"{POINT_NAMES[i]}, {tag}")
        ax.axhline(0.8, color="grey", lw=0.7)
        ax.axvline(0.3, color="grey", lw=0.7)
        ax.axvline(0.5, color="grey", lw=0.7, ls=":")
        ax.axhspan(0.95, 1.05, color="grey", alpha=0.15)
        ax.axhline(1.1, color="red", lw=0.7, ls=":")
        ax.set_title(f"{JOINTS[j]}: tuned PID on the linear model")
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel("angle / reference step")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def command_steps(small: list[StepComparison], large: list[StepComparison], path: pathlib.Path) -> None:
    """Open-loop command steps, linear (dashed) against non-linear (solid): small in the top row, large below."""
    fig, axes = plt.subplots(2, len(small), figsize=(3.2 * len(small), 6), squeeze=False)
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
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sine(comparison: SineComparison, path: pathlib.Path) -> None:
    """Fig. 8: the same PID tracking the sine on the linear model and on the non-linear simulator."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ref, nl, lin = (paper_from_model(x) for x in (comparison.reference, comparison.nonlinear, comparison.linear))
    for j in range(2):
        ax = axes[j]
        ax.plot(comparison.time, np.degrees(ref[:, j]), "k", lw=1, label="reference")
        ax.plot(comparison.time, np.degrees(nl[:, j]), label="non-linear simulator")
        ax.plot(comparison.time, np.degrees(lin[:, j]), "--", label="linear model"
                + ("" if comparison.stable else " (unstable loop)"))
        ax.set_ylabel(f"{JOINTS[j]} (deg)")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Sine tracking, linear against non-linear model (paper Fig. 8)")
    axes[1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
