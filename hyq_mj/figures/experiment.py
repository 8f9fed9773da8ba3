"""The paper's figures from simulated runs: Fig. 5 (walking cycle and workspaces), Fig. 9 (PID against gain
scheduling), and the simulated part of Fig. 8 (sine tracking). Angles are drawn in the paper's convention.

Each function saves its figure and returns it: a ``matplotlib.figure.Figure`` on the Agg canvas, built without
pyplot and without choosing a backend, so importing this module leaves a notebook's or a script's matplotlib as it
was (a returned figure displays in a notebook)."""

from __future__ import annotations

import pathlib

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hyq_mj.control.paper import OPERATING_POINTS
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.leg.conventions import paper_from_model
from hyq_mj.experiments.tracking import Run
from hyq_mj.experiments.gait import CycloidGait, gait_agreement

# PID 1 green, PID 2 white in the paper (light grey here, so that it shows against the page), PID 3 yellow
WORKSPACE_COLOURS = ("#b7e1a1", "#dcdcdc", "#fff2a8")
WORKSPACE_LABELS = ("PID 1 workspace", "PID 2 workspace (white in the paper)", "PID 3 workspace")
JOINT_NAMES = ("hip θ_H", "knee θ_K")
JOINT_COLOURS = ("C0", "C3")
POINT_MARKERS = ("s", "D")  # Table 2's points: squares on the hip, diamonds on the knee
POINT_SIZES = (9, 6)  # the knee's diamond shows inside the hip's square where they coincide (PID 2)


def new_figure(**kwargs) -> Figure:
    """A ``Figure`` with constrained layout on its own Agg canvas (no pyplot state)."""
    fig = Figure(layout="constrained", **kwargs)
    FigureCanvasAgg(fig)
    return fig


def _deg(q: np.ndarray) -> np.ndarray:
    return np.degrees(paper_from_model(q))


def _shade(ax, time: np.ndarray, workspace: np.ndarray) -> None:
    """Shade the time intervals of each workspace."""
    edges = np.flatnonzero(np.diff(workspace)) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(time) - 1]])
    for a, b in zip(starts, ends):
        ax.axvspan(time[a], time[b], color=WORKSPACE_COLOURS[workspace[a]], alpha=0.6, lw=0)


def walking_cycle(gait: CycloidGait, workspaces: Workspaces, path: pathlib.Path) -> Figure:
    """Fig. 5: hip and knee references over one cycle, the workspaces, and Table 2's linearisation points.

    Each (θ_H, θ_K) pair of Table 2 is drawn at the time the cycle comes nearest to it inside its workspace
    (``trajectory.gait_agreement``): a square on the hip, a diamond on the knee; a dotted stroke joins a point to its
    curve where the cycle misses it."""
    t = np.linspace(0.0, gait.period, 2001)
    theta = _deg(gait.joint_angles(t))
    shared = workspaces.selector is not None
    fig = new_figure(figsize=(8.5, 5.5 if shared else 7.5))
    axes = fig.subplots(1 if shared else 2, 1, sharex=True, squeeze=False)[:, 0]
    try:
        nearest = gait_agreement(gait).point_times
    except ValueError:  # a gait of the user's that misses a workspace: no points to draw
        nearest = np.zeros(0)
    for j in range(2):
        ax = axes[0 if shared else j]
        ws = np.array([workspaces.classify(x)[j] for x in gait.joint_angles(t)])
        if j == 0 or not shared:
            _shade(ax, t, ws)
        ax.plot(t, theta[:, j], lw=2, color=JOINT_COLOURS[j])
        for i, (tp, point) in enumerate(zip(nearest, OPERATING_POINTS)):
            target = np.degrees(point[j])
            on_curve = _deg(gait.joint_angles(tp))[j]
            if abs(on_curve - target) > 0.5:
                ax.plot([tp, tp], [target, on_curve], ":", color=JOINT_COLOURS[j], lw=1.2)
            ax.plot(tp, target, POINT_MARKERS[j], ms=POINT_SIZES[j], mfc=JOINT_COLOURS[j], mec="k", mew=1.0)
            ax.annotate(f"{i + 1}", (tp, target), textcoords="offset points", xytext=(6, 4), fontsize=7)
        ax.set_ylabel("angle (deg)" if shared else f"{JOINT_NAMES[j]} (deg)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time in the cycle (s)")
    handles = [Patch(fc=c, ec="0.5", alpha=0.6, label=n) for c, n in zip(WORKSPACE_COLOURS, WORKSPACE_LABELS)]
    handles += [Line2D([], [], color=JOINT_COLOURS[j], lw=2, label=JOINT_NAMES[j]) for j in range(2)]
    handles += [Line2D([], [], ls="", marker=POINT_MARKERS[j], ms=POINT_SIZES[j], mfc=JOINT_COLOURS[j], mec="k",
                       label=f"Table 2 point, {JOINT_NAMES[j].split()[0]} (1-3: PID 1-3)") for j in range(2)]
    handles.append(Line2D([], [], ls=":", color="0.3", label="the cycle's miss at that time"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle("Walking cycle (composite cycloid foot path) and PID workspaces (paper Fig. 5)")
    fig.savefig(path, dpi=120)
    return fig


def comparison(pid: Run, scheduled: Run, path: pathlib.Path) -> Figure:
    """Fig. 9: reference, classic PID and gain scheduling for each joint over the last period, with the errors."""
    fig = new_figure(figsize=(11, 7))
    axes = fig.subplots(2, 2, sharex=True)
    window = pid.time > pid.time[-1] - pid.period
    t = pid.time[window] - pid.time[window][0]
    for j in range(2):
        ax = axes[0, j]
        ax.plot(t, _deg(pid.reference[window])[:, j], "k", lw=2, label="reference")
        ax.plot(t, _deg(pid.q[window])[:, j], "C0", label="PID")
        ax.plot(t, _deg(scheduled.q[window])[:, j], "C1--", label="PID with GS")
        ax.set_title(JOINT_NAMES[j])
        ax.set_ylabel("angle (deg)")
        ax.grid(alpha=0.3)
        err = axes[1, j]
        err.plot(t, np.degrees(pid.error[window, j]), "C0")
        err.plot(t, np.degrees(scheduled.error[window, j]), "C1--")
        err.axhline(0, color="0.5", lw=0.8)
        err.set_ylabel("error, reference − angle (deg)")
        err.set_xlabel("time in the period (s)")
        err.grid(alpha=0.3)
    fig.legend(handles=axes[0, 0].get_lines(), loc="outside lower center", ncol=3, fontsize=9)
    fig.suptitle("Trajectory following: classic PID against PID with gain scheduling (last period)")
    fig.savefig(path, dpi=120)
    return fig


def sine(run: Run, path: pathlib.Path) -> Figure:
    """Fig. 8 (simulated part): sine reference and the non-linear model's response under the classic PID."""
    fig = new_figure(figsize=(8, 6.5))
    axes = fig.subplots(2, 1, sharex=True)
    for j in range(2):
        ax = axes[j]
        ax.plot(run.time, _deg(run.reference)[:, j], "k", lw=2, label="reference")
        ax.plot(run.time, _deg(run.q)[:, j], "C2", label="non-linear model (hyq_mj)")
        ax.set_ylabel(f"{JOINT_NAMES[j]} (deg)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.legend(handles=axes[0].get_lines(), loc="outside lower center", ncol=2, fontsize=9)
    fig.suptitle("Sine tracking under the classic PID (PID 2 × scale factors)")
    fig.savefig(path, dpi=120)
    return fig
