"""The summary figure of a sweep: a metric of each joint against the swept parameters (a bare ``Figure`` on the
Agg canvas, no pyplot state)."""

from __future__ import annotations

import pathlib

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter

from hyq_mj.experiments.tracking import JOINTS
from hyq_mj.figures.experiment import new_figure
from hyq_mj.sweep.tasks import UNITS

MAX_PANELS = 4  # numeric parameters drawn, at most
MAX_LINES = 10  # groups drawn as lines; more are drawn as points


def summary(table: pd.DataFrame, swept: list[str], metric: str, path: pathlib.Path, *, title: str = "") -> Figure:
    """``metric`` of the hip (top) and the knee (bottom) against each numeric swept parameter (one column each),
    coloured by the swept words (controller, scene) and joined by lines where only one number is swept; without
    numeric ones, one bar per row.
    Rows whose simulation blew up are left out. Saved to ``path`` and returned."""
    ok = table[table["error"] == ""] if "error" in table else table
    numeric = [c for c in swept if pd.api.types.is_numeric_dtype(table[c])][:MAX_PANELS]
    words = [c for c in swept if not pd.api.types.is_numeric_dtype(table[c])]
    # one numeric parameter: a line per combination of the others; several: points, coloured by the words only
    joined = len([c for c in swept if pd.api.types.is_numeric_dtype(table[c])]) == 1
    unit = UNITS.get(metric, "")
    fig = new_figure(figsize=(max(6.4, 4.2 * len(numeric) + 2.0), 6.4))
    axes = fig.subplots(2, max(1, len(numeric)), squeeze=False)
    for j, joint in enumerate(JOINTS):
        column = f"{metric}_{joint}"
        if not numeric:
            ax = axes[j, 0]
            labels = [", ".join(str(r[c]) for c in swept) for _, r in ok.iterrows()]
            ax.bar(np.arange(len(ok)), ok[column].to_numpy())
            ax.set_xticks(np.arange(len(ok)), labels, rotation=60, ha="right", fontsize=7)
            ax.set_ylabel(f"{joint} {metric} ({unit})")
            continue
        for k, x in enumerate(numeric):
            ax = axes[j, k]
            groups = list(ok.groupby(words, sort=True)) if words else [((), ok)]
            lines = len(groups) <= MAX_LINES
            for key, group in groups:
                key = key if isinstance(key, tuple) else (key,)
                label = ", ".join(f"{c} = {v}" for c, v in zip(words, key)) or None
                group = group.sort_values(x)
                style = "o-" if joined and lines and len(group) > 1 else "o"
                ax.plot(group[x].to_numpy(), group[column].to_numpy(), style, ms=3, label=label if lines else None,
                        color=None if lines else "C0")
            ax.set_xlabel(x)
            span = np.nanmax(np.abs(ok[x].to_numpy(dtype=float))) if len(ok) else 1.0
            if span >= 1e4 or 0 < span <= 1e-2:  # 10 M rather than 1.0 with 1e7 beside the axis
                ax.xaxis.set_major_formatter(EngFormatter())
            ax.set_ylabel(f"{joint} {metric} ({unit})")
            ax.grid(alpha=0.3)
            if lines and words and j == 0 and k == len(numeric) - 1:
                ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=120)
    return fig


def swept_columns(table: pd.DataFrame, names: list[str]) -> list[str]:
    """The columns among ``names`` that take more than one value in ``table``."""
    return [n for n in names if n in table and table[n].nunique(dropna=False) > 1]

