"""The report's figures, on bare ``matplotlib.figure.Figure`` objects (no pyplot state, no backend switch), each
returned as PNG bytes."""

from __future__ import annotations

import io
import math

import numpy as np
from matplotlib.figure import Figure

from hyq_mj.compare.locate import Location
from hyq_mj.compare.replay import Prediction, nrmse

SHADE = "#f4a6a6"


def png(fig: Figure) -> bytes:
    """``fig`` as PNG bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    return buffer.getvalue()


def _shade(ax: object, location: Location) -> None:
    for w in location.flagged:
        ax.axvspan(w.start, w.end, color=SHADE, alpha=0.35, lw=0)


def residuals_over_time(location: Location) -> bytes:
    """Every channel's residual over its noise std along the recording, flagged windows shaded."""
    obs = location.replay.observations
    t = obs.recording.time
    z = location.replay.residual / obs.sigma
    groups = [("angles", [n for n in obs.names if n.startswith("q_")]),
              ("pressures", [n for n in obs.names if n.startswith("p_")])]
    groups = [g for g in groups if g[1]]
    fig = Figure(figsize=(11, 2.6 * len(groups)), layout="constrained")
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (title, names) in zip(axes, groups):
        _shade(ax, location)
        for n in names:
            ax.plot(t, z[:, obs.names.index(n)], lw=0.6, label=n)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel("residual / noise std")
        ax.set_title(f"replay residuals, {title} (flagged windows shaded)", fontsize=10)
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    axes[-1].set_xlabel("time (s)")
    return png(fig)


def equation_residuals(location: Location) -> bytes | None:
    """Each equation's residual over its noise level along the recording, flagged windows shaded."""
    names = location.equation_names
    if not names:
        return None
    t = location.replay.observations.recording.time
    fig = Figure(figsize=(11, 1.5 * len(names) + 0.6), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for m, (ax, n) in enumerate(zip(axes, names)):
        _shade(ax, location)
        ax.fill_between(t, -1, 1, color="#cccccc", lw=0, label="noise level")
        ax.plot(t, location.equation_residual[:, m] / location.equation_level[m], lw=0.6, color="C0")
        ax.set_ylabel(n.replace("continuity_", "cont. ").replace("torque_", "torque "), fontsize=8)
    axes[0].set_title("residual per equation over its noise level (grey: ±1)", fontsize=10)
    axes[-1].set_xlabel("time (s)")
    return png(fig)


def condition_map(location: Location) -> bytes:
    """The residuals' RMS over their noise inside each operating condition (and outside, for comparison), and
    against each joint's position."""
    conds = list(location.condition_map)
    signals = list(next(iter(location.condition_map.values()))) if conds else []
    fig = Figure(figsize=(11, 3.2 + 0.28 * len(conds)), layout="constrained")
    left, right = fig.subfigures(1, 2, width_ratios=[1.6, 1.0])
    ax = left.subplots()
    if conds and signals:
        ratio = np.array([[location.condition_map[c][s]["inside"] for s in signals] for c in conds])
        shown = np.where(np.isfinite(ratio), ratio, np.nan)
        image = ax.imshow(np.log10(np.clip(shown, 0.1, 1e3)), aspect="auto", cmap="magma_r", vmin=-0.5, vmax=2)
        ax.set_xticks(range(len(signals)), [s.replace("continuity_", "c_") for s in signals], rotation=60,
                      fontsize=7, ha="right")
        ax.set_yticks(range(len(conds)), [f"{c} ({location.condition_map[c][signals[0]]['fraction']:.0%})"
                                          for c in conds], fontsize=7)
        for i in range(len(conds)):
            for j in range(len(signals)):
                if np.isfinite(ratio[i, j]):
                    ax.text(j, i, f"{ratio[i, j]:.1f}", ha="center", va="center", fontsize=6)
        left.colorbar(image, ax=ax, label="log10 RMS / noise, inside the condition")
    ax.set_title("residual inside each operating condition (share of samples)", fontsize=10)
    axes = right.subplots(len(location.position_map), 1, squeeze=False)[:, 0]
    for axp, (joint, entry) in zip(axes, location.position_map.items()):
        edges = np.degrees(entry["edges"])
        centres = 0.5 * (edges[1:] + edges[:-1])
        for s in signals:
            if s.endswith(joint) or f"_{joint}" in s:
                axp.plot(centres, entry[s], marker="o", ms=3, lw=0.8, label=s)
        axp.set_yscale("log")
        axp.set_xlabel(f"{joint} angle (deg)")
        axp.set_ylabel("RMS / noise")
        axp.legend(fontsize=6)
    axes[0].set_title("against joint position", fontsize=10)
    return png(fig)


def worst_windows(location: Location, *, count: int = 3) -> bytes:
    """Measured and predicted signals in the windows that depart most (the head, shaded, with the trajectory
    fitted to it dotted)."""
    replay = location.replay
    obs, wins = replay.observations, replay.windows
    score = np.nanmax(np.concatenate([location.channel_ratio, location.equation_ratio], axis=1), axis=1)
    order = [int(k) for k in np.argsort(-np.nan_to_num(score, nan=-1.0))[:count]]
    channels = [n for n in obs.names if n != "p_supply"]
    fig = Figure(figsize=(11, 2.2 * len(channels)), layout="constrained")
    axes = fig.subplots(len(channels), len(order), squeeze=False, sharex="col")
    t = obs.recording.time
    for col, k in enumerate(order):
        sl = wins.covered(k)
        ev = wins.evaluated(k)
        for row, n in enumerate(channels):
            ax = axes[row, col]
            c = obs.names.index(n)
            scale, unit = (180 / math.pi, "deg") if n.startswith("q_") else (1e-6, "MPa")
            ax.plot(t[sl], obs.values[sl, c] * scale, lw=0.6, color="k", label="measured")
            fitted = obs.from_trajectory(replay.trajectory)[k, : ev.start - sl.start - 1, c]
            ax.plot(t[sl.start + 1 : ev.start], fitted * scale, lw=0.8, color="C3", ls=":", label="fitted head")
            ax.plot(t[ev], replay.prediction.values[ev, c] * scale, lw=0.9, color="C3", label="predicted")
            head = slice(sl.start, ev.start)
            ax.axvspan(t[head.start], t[max(head.start, head.stop - 1)], color="#dddddd", lw=0)
            ax.set_ylabel(f"{n} ({unit})", fontsize=8)
            if row == 0:
                ax.set_title(f"window {k}: {t[ev.start]:.2f}-{t[ev.stop - 1]:.2f} s (score {score[k]:.1f})",
                             fontsize=9)
        axes[-1, col].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    return png(fig)


def noise_floor(location: Location, baselines: dict[str, Prediction]) -> bytes:
    """The noise floor per channel, and the NRMSE of the replay (and the baselines) over it."""
    obs = location.replay.observations
    fig = Figure(figsize=(11, 3.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    stds = [obs.floor.std(n) for n in obs.names]
    units = ["rad" if n.startswith("q_") else "Pa" for n in obs.names]
    ax1.bar(range(len(obs.names)), [s * (1e6 if u == "rad" else 1e-3) for s, u in zip(stds, units)], color="C0")
    ax1.set_xticks(range(len(obs.names)), obs.names, rotation=45, fontsize=8)
    ax1.set_ylabel("noise std (µrad for angles, kPa for pressures)")
    ax1.set_title("noise floor", fontsize=10)
    runs = {"replay": location.nrmse, **{k: nrmse(obs, p) for k, p in baselines.items()}}
    width = 0.8 / len(runs)
    for i, (name, values) in enumerate(runs.items()):
        ratio = [values[n] / location.floor_nrmse[n] if location.floor_nrmse[n] > 0 else math.nan for n in obs.names]
        ax2.bar(np.arange(len(obs.names)) + i * width, ratio, width=width, label=name)
    ax2.axhline(1.0, color="k", lw=0.8)
    ax2.axhline(1.2, color="k", lw=0.8, ls="--")
    ax2.set_yscale("log")
    ax2.set_xticks(np.arange(len(obs.names)) + 0.4 - width / 2, obs.names, rotation=45, fontsize=8)
    ax2.set_ylabel("NRMSE / noise floor's")
    ax2.set_title("NRMSE over the noise floor (dashed: 1.2)", fontsize=10)
    ax2.legend(fontsize=8)
    return png(fig)
