"""The paper's figures from simulated runs: Fig. 5 (walking cycle and workspaces), Fig. 9 (PID against gain
scheduling), and the simulated part of Fig. 8 (sine tracking). Angles are drawn in the paper's convention."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from hyq_mj.control.paper import OPERATING_POINTS  # noqa: E402
from hyq_mj.control.scheduling import Workspaces  # noqa: E402
from hyq_mj.conventions import paper_from_model  # noqa: E402
from hyq_mj.experiment import Run  # noqa: E402
from hyq_mj.trajectory import CycloidGait  # noqa: E402

WORKSPACE_COLOURS = ("#b7e1a1", "#ffffff", "#fff2a8")  # PID 1 green, PID 2 white, PID 3 yellow (as in Fig. 5)
JOINT_NAMES = ("hip θ_H", "knee θ_K")


def _deg(q: np.ndarray) -> np.ndarray:
    return np.degrees(paper_from_model(q))


def _shade(ax, time: np.ndarray, workspace: np.ndarray) -> None:
    """Shade the time intervals of each workspace."""
    edges = np.flatnonzero(np.diff(workspace)) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(time) - 1]])
    for a, b in zip(starts, ends):
        ax.axvspan(time[a], time[b], color=WORKSPACE_COLOURS[workspace[a]], alpha=0.6, lw=0)


def walking_cycle(gait: CycloidGait, workspaces: Workspaces, path: pathlib.Path) -> None:
    """Fig. 5: hip and knee references over one cycle, the workspaces, the linearisation points."""
    t = np.linspace(0.0, gait.period, 2001)
    q = gait.joint_angles(t)
    shared = workspaces.selector is not None
    fig, axes = plt.subplots(1 if shared else 2, 1, figsize=(8, 4.5 if shared else 6), sharex=True, squeeze=False)
    for j in range(2):
        ax = axes[0 if shared else j, 0]
        ws = np.array([workspaces.classify(x)[j] for x in q])
        if j == 0 or not shared:
            _shade(ax, t, ws)
        ax.plot(t, _deg(q)[:, j], lw=2, label=JOINT_NAMES[j], color=("C0", "C3")[j])
        for w, point in enumerate(OPERATING_POINTS):
            inside = ws == w
            if inside.any():  # at the time in the workspace where the angle is nearest the operating point
                nearest = np.argmin(np.abs(_deg(q)[inside, j] - np.degrees(point[j])))
                ax.plot(t[inside][nearest], np.degrees(point[j]), "ks", ms=6)
        ax.set_ylabel("angle (deg)")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right")
    axes[-1, 0].set_xlabel("time in the cycle (s)")
    handles = [plt.Rectangle((0, 0), 1, 1, fc=c, ec="0.5") for c in WORKSPACE_COLOURS]
    axes[0, 0].legend(handles + axes[0, 0].get_legend_handles_labels()[0],
                      ["PID 1", "PID 2", "PID 3"] + axes[0, 0].get_legend_handles_labels()[1], loc="upper center",
                      ncol=5, fontsize=8)
    axes[0, 0].set_title("Walking cycle (composite cycloid foot path) and PID workspaces; ■ linearisation points")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def comparison(pid: Run, scheduled: Run, path: pathlib.Path) -> None:
    """Fig. 9: reference, classic PID and gain scheduling for each joint over the last period, with the errors."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    window = pid.time > pid.time[-1] - pid.period
    t = pid.time[window] - pid.time[window][0]
    for j in range(2):
        ax = axes[0, j]
        ax.plot(t, _deg(pid.reference[window])[:, j], "k", lw=2, label="reference")
        ax.plot(t, _deg(pid.q[window])[:, j], "C0", label="PID")
        ax.plot(t, _deg(scheduled.q[window])[:, j], "C1--", label="PID with GS")
        ax.set_title(JOINT_NAMES[j])
        ax.set_ylabel("angle (deg)")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        err = axes[1, j]
        err.plot(t, np.degrees(pid.error[window, j]), "C0", label="PID")
        err.plot(t, np.degrees(scheduled.error[window, j]), "C1--", label="PID with GS")
        err.axhline(0, color="0.5", lw=0.8)
        err.set_ylabel("error (deg)")
        err.set_xlabel("time in the period (s)")
        err.grid(alpha=0.3)
        err.legend(fontsize=8)
    fig.suptitle("Trajectory following: classic PID against PID with gain scheduling (last period)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sine(run: Run, path: pathlib.Path) -> None:
    """Fig. 8 (simulated part): sine reference and the non-linear model's response under the classic PID."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j in range(2):
        ax = axes[j]
        ax.plot(run.time, _deg(run.reference)[:, j], "k", lw=2, label="reference")
        ax.plot(run.time, _deg(run.q)[:, j], "C2", label="non-linear model (hyq_mj)")
        ax.set_ylabel(f"{JOINT_NAMES[j]} (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("Sine tracking under the classic PID (PID 2 × scale factors)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
