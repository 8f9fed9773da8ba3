"""What a diagnosis writes: ``diagnosis.json`` (the issue's keys) and ``report.html`` (self-contained, figures
embedded as PNGs drawn with matplotlib's object API)."""

from __future__ import annotations

import base64
import html
import io
import json
import math
import pathlib

import numpy as np
from matplotlib.figure import Figure

from hyq_mj.diagnose.candidates import Candidate
from hyq_mj.diagnose.run import HOLD_WEAK, Diagnosis, holds_still, identifiable
from hyq_mj.diagnose.select import RIVAL, Score, alone, beyond_structure, finding, name_of, rivals, significant

EQUATIONS = {
    "friction": "torque balance", "payload_mass": "torque balance", "valve_overlap": "chamber continuity",
    "internal_leakage": "chamber continuity", "external_leakage": "chamber continuity",
    "entrained_air": "chamber continuity", "bulk_modulus": "chamber continuity", "spool_bandwidth": "chamber continuity",
    "supply_droop": "supply balance", "sensor_delay": "sensor consistency", "encoder_offset": "sensor consistency",
}
"""The equation whose residual an effect changes first (issue 10's per-equation residuals)."""


def _number(x: float) -> float | None:
    return float(x) if math.isfinite(float(x)) else None


def _value(name: str, p: dict) -> str:
    """A fitted parameter as the report writes it: value ± std and unit, or that the recording does not identify it
    (no std: the held-out cost did not move with it)."""
    if p["std"] is None:
        return f"{name} = {p['value']:.3g} {p['unit']} (not identified by this recording)"
    return f"{name} = {p['value']:.3g} ± {p['std']:.2g} {p['unit']}"


def _windows(d: Diagnosis, rows: np.ndarray) -> list[list[float]]:
    bounds = d.replay.windows.bounds(d.replay.observations.recording.time)
    return [[round(float(a), 4), round(float(b), 4)] for a, b in bounds[d.held.index[rows]]]


def _conditions(d: Diagnosis, rows: np.ndarray) -> list[str]:
    """The operating conditions of the held-out windows ``rows``: at rest, moving, with velocity reversals."""
    rec = d.replay.observations.recording
    out = set()
    for k in d.held.index[rows]:
        sl = d.replay.windows.evaluated(int(k))
        dq = np.diff(rec.q[sl], axis=0) / 1e-3
        if dq.size == 0:
            continue
        out.add("holds at rest" if np.max(np.abs(dq)) < 0.05 else "moving")
        if np.any(np.diff(np.sign(dq[np.abs(dq) > 0.05]), axis=0) != 0):
            out.add("velocity reversals")
    return sorted(out)


def _evidence(d: Diagnosis, s: Score, name: str) -> dict:
    drop = s.per_window[:, 0] - s.per_window[:, 1]
    rows = np.argsort(-drop)[: max(1, min(5, int(np.sum(drop > 0))))]
    names = d.replay.observations.names
    better = (s.per_channel[:, 0] - s.per_channel[:, 1]) / np.maximum(s.per_channel[:, 0], 1e-300)
    return {"windows": _windows(d, rows), "channels": [n for n, g in zip(names, better) if g > 0.2],
            "conditions": _conditions(d, rows), "equations": [EQUATIONS[name]]}


def _parameters(c: Candidate, values: np.ndarray, std: np.ndarray) -> dict:
    return {p: {"value": _number(v), "std": _number(e), "unit": u}
            for p, v, e, u in zip(c.parameter_names(), values, std, c.units())}


def summary(d: Diagnosis, *, source: str) -> dict:
    """``diagnosis.json``'s content."""
    before, after = d.nrmse(0), d.nrmse(1)
    still = holds_still(d.recording)
    effects = []
    if d.verdict == "found" and d.selected is not None:
        s = d.selected
        for c, v, e in zip(s.fit.candidates, s.fit.values, s.fit.std):
            effects.append({"name": c.name, "label": c.label, "joints": list(c.joints),
                            "chamber": c.chamber, "parameters": _parameters(c, v, e),
                            "evidence": _evidence(d, s, c.name), "nrmse_before": before, "nrmse_after": after,
                            "score": _number(s.score), "gain": _number(s.gain)})
    cands = []
    for t in d.tried:
        entry = {"name": t.candidate.name, "label": t.candidate.label, "joints": list(t.candidate.joints),
                 "screen": round(t.screen, 6), "score": None, "gain": None, "minimum": None, "finding": False,
                 "parameters": None}
        if t.score is not None:
            entry.update(score=_number(t.score.score), gain=_number(t.score.gain),
                         minimum=d.thresholds.minimum_for(t.candidate.label),
                         finding=bool(finding(t.score, d.thresholds, d.weak)),
                         parameters=_parameters(t.candidate, t.score.fit.values[0], t.score.fit.std[0]))
        cands.append(entry)
    cands.sort(key=lambda e: (e["score"] is None, -(e["score"] or 0.0), -e["screen"]))
    unexplained = []
    if d.verdict == "unexplained":
        s = d.selected if d.selected is not None else None
        left = d.predicted[1] if s is not None else d.predicted[0]
        r2 = d.held.residuals(left[None])[0] ** 2
        per_window = r2.mean(axis=(1, 2))
        rows = np.argsort(-per_window)[:5]
        per_channel = r2.mean(axis=(0, 1))
        names = d.replay.observations.names
        unexplained.append({
            "windows": _windows(d, rows),
            "channels": [names[i] for i in np.argsort(-per_channel)[:3]],
            "conditions": _conditions(d, rows),
            "equations": sorted({EQUATIONS[c.name] for c in s.fit.candidates}) if s is not None else [],
            "residual_left": _number(s.after / s.before) if s is not None else 1.0,
            "floors_left": _number(s.after / s.n) if s is not None else None,  # mean squared, noise-floor units
            "best_partial": s.fit.label if s is not None else None,
            "nominal_floors": _number(s.before / s.n) if s is not None else None,  # the nominal model's, likewise
            # no candidate is significant: the verdict rests on the nominal residual alone (``Thresholds.structure``)
            "structure": bool(s is not None and not significant(s, d.thresholds)
                              and beyond_structure(s, d.thresholds)),
            # a significant fit of a candidate this recording cannot attribute (on a hold: ``run.HOLD_WEAK``)
            "unattributed": ({"label": s.fit.label, "gain": _number(s.gain), "why": HOLD_WEAK.get(name_of(s.label))}
                             if s is not None and name_of(s.label) in d.weak and significant(s, d.thresholds)
                             else None)})
    close = []
    if d.verdict == "found" and d.selected is not None:
        first = alone(d.ranking, d.selected)
        close = [{"label": r.label, "gain": _number(r.gain),
                  "times_left": _number(r.after / first.after) if first.after > 0 else None}
                 for r in rivals(d.ranking, d.selected, d.thresholds, weak=d.weak)] if first is not None else []
    obs = d.replay.observations
    return {"verdict": d.verdict, "effects": effects, "candidates": cands, "rivals": close,
            "noise_floor": {n: float(v) for n, v in zip(obs.names, obs.sigma)},
            "unexplained": unexplained, "recording": source, "elapsed_s": round(d.elapsed_s, 3),
            "angles_only": d.angles_only, "holds_still": still, "identifiable": identifiable(d, still=still),
            "held_out_windows": int(len(d.held)), "training_windows": int(len(d.train))}


def sentence(d: Diagnosis, data: dict) -> str:
    """The verdict in one sentence (and, where the recording identifies some candidates weakly, which and why)."""
    weak = {k: v.removeprefix("weak: ") for k, v in data.get("identifiable", {}).items() if v.startswith("weak")}
    if data["verdict"] == "found":
        parts = []
        for e in data["effects"]:
            p = ", ".join(_value(k, v) for k, v in e["parameters"].items() if v["value"] is not None)
            parts.append(f"{e['label']} ({p})")
        names = dict.fromkeys(e["label"].split("[")[0] for e in data["effects"])
        caveats = "".join(f" This recording identifies {n} weakly: {weak[n]}." for n in names if n in weak)
        first = data["effects"][0]["label"]
        for r in data.get("rivals") or []:
            times = f"{r['times_left']:.2g} times" if r.get("times_left") is not None else f"at most {RIVAL:g} times"
            caveats += (f" A fit of {r['label']} alone removes {100 * r['gain']:.0f} % and leaves {times} what "
                        f"{first} alone leaves: this recording tells the two apart only weakly.")
        return (f"The model lacks {' and '.join(parts)}: adding {'them' if len(parts) > 1 else 'it'} removes "
                f"{100 * data['effects'][0]['gain']:.0f} % of the held-out residual." + caveats)
    if data["verdict"] == "none":
        hidden = sorted(n for n in weak if n in HOLD_WEAK)  # weak for the hold, not for want of pressures
        still = (f" The leg held still, so {', '.join(hidden)} would barely change this recording: the verdict does "
                 "not rule them out (a recording with motion, steps or a chirp, would)."
                 if data.get("holds_still") and hidden else "")
        return ("No candidate effect removes enough of the held-out residual: the model agrees with the recording."
                + still)
    u = data["unexplained"][0]
    if u.get("unattributed"):
        w = u["unattributed"]
        why = f": {w['why']}" if w.get("why") else ""
        return (f"Structure remains that this recording cannot attribute: a fit of {w['label']} removes "
                f"{100 * w['gain']:.0f} % of the held-out residual, but the leg held still{why}. A recording with "
                "motion (steps or a chirp) would tell.")
    left = f", {u['floors_left']:.3g} times the noise floor" if u.get("floors_left") is not None else ""
    partial = f" (the best candidate, {u['best_partial']}, leaves {100 * u['residual_left']:.0f} %{left})" \
        if u["best_partial"] else ""
    where = f"; it is largest in the windows {u['windows'][:3]} s, channels {', '.join(u['channels'])}."
    if u.get("structure"):
        return (f"The model misses this recording by {u['nominal_floors']:.3g} times the noise floor, more than the "
                f"structure level of {d.thresholds.structure:.4g} (by default twice the most a well-modelled leg's "
                "recording left), and no candidate removes enough of it" + partial + where)
    return "Significant structure remains that no candidate removes" + partial + where


def _png(fig: Figure) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _overlays(d: Diagnosis) -> Figure:
    names = d.replay.observations.names
    channels = [i for i, n in enumerate(names) if n != "p_supply"]
    drop = np.nansum((d.held.observed - d.predicted[0]) ** 2 / d.held.sigma ** 2, axis=(1, 2))
    rows = np.argsort(-drop)[:3]
    fig = Figure(figsize=(4 * len(rows), 1.8 * len(channels)))
    axes = fig.subplots(len(channels), len(rows), squeeze=False)
    dt = 1e-3
    for j, k in enumerate(rows):
        start = d.replay.windows.evaluated(int(d.held.index[k])).start
        t = (start + np.arange(d.held.observed.shape[1])) * dt
        for i, c in enumerate(channels):
            ax = axes[i, j]
            unit = 1.0 if names[c].startswith("q") else 1e-5
            ax.plot(t, d.held.observed[k, :, c] * unit, "k", lw=1, label="measured")
            ax.plot(t, d.predicted[0, k, :, c] * unit, "C3", lw=1, label="nominal")
            if d.verdict != "none":  # a none's final model is the nominal one
                ax.plot(t, d.predicted[1, k, :, c] * unit, "C0--", lw=1, label=(
                    "with the effects found" if d.verdict == "found" else "with the best candidate (partial)"))
            ax.set_ylabel(f"{names[c]} ({'rad' if unit == 1.0 else 'bar'})", fontsize=7)
            ax.tick_params(labelsize=6)
    axes[0, 0].legend(fontsize=6)
    axes[-1, 0].set_xlabel("time (s)", fontsize=7)
    fig.tight_layout()
    return fig


def _residual_map(d: Diagnosis) -> Figure:
    names = d.replay.observations.names
    fig = Figure(figsize=(9, 3))
    axes = fig.subplots(1, 2)
    after = {"found": "with the effects found", "none": "no effect found: the nominal model"}.get(
        d.verdict, "with the best candidate (partial)")
    for ax, which, title in zip(axes, (0, 1), ("nominal model", after)):
        r2 = d.held.residuals(d.predicted[which][None])[0] ** 2
        image = np.log10(np.maximum(r2.mean(axis=1).T, 1e-3))
        shown = ax.imshow(image, aspect="auto", vmin=0.0, vmax=max(1.0, float(image.max())), cmap="magma")
        ax.set_yticks(range(len(names)), names, fontsize=7)
        ax.set_xlabel("held-out window", fontsize=7)
        ax.set_title(title, fontsize=8)
        fig.colorbar(shown, ax=ax, label="log10 mean (residual / noise)²")
    fig.tight_layout()
    return fig


def _ranking(data: dict) -> Figure:
    fitted = [c for c in data["candidates"] if c["gain"] is not None]
    fig = Figure(figsize=(6, 0.4 * max(len(fitted), 1) + 1))
    ax = fig.subplots()
    ax.barh([c["label"] for c in fitted][::-1], [100 * max(c["gain"], -1.0) for c in fitted][::-1], color="C0")
    ax.set_xlabel("held-out residual removed (%)")
    ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig


def page(d: Diagnosis, data: dict) -> str:
    """``report.html``."""
    rows = []
    for c in data["candidates"]:
        params = "; ".join(_value(k, v) for k, v in (c["parameters"] or {}).items() if v["value"] is not None)
        gain = "" if c["gain"] is None else f"{100 * c['gain']:.1f} %"
        score = "" if c["score"] is None else f"{c['score']:.0f}"
        rows.append(f"<tr><td>{html.escape(c['label'])}</td><td>{100 * c['screen']:.1f} %</td><td>{gain}</td>"
                    f"<td>{score}</td><td>{html.escape(params)}</td></tr>")
    ident = "".join(f"<li>{html.escape(k)}: {html.escape(v)}</li>" for k, v in data["identifiable"].items())
    figures = [("Ranking", _ranking(data)), ("Held-out windows: measured, nominal, with the effects found",
                                             _overlays(d)), ("Residual maps before and after", _residual_map(d))]
    imgs = "".join(f"<h2>{html.escape(t)}</h2><img src='data:image/png;base64,{_png(f)}'/>" for t, f in figures)
    note = ("<p>This recording has angles only: the oil's effects are weakly identifiable from it.</p>"
            if data["angles_only"] else "")
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>Diagnosis</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}td,th{{padding:2px 8px;font-size:13px}}</style>
</head><body><h1>Diagnosis of {html.escape(data['recording'])}</h1>
<p><b>Verdict: {html.escape(data['verdict'])}.</b> {html.escape(sentence(d, data))}</p>{note}
<p>{data['training_windows']} training and {data['held_out_windows']} held-out windows; {data['elapsed_s']:.1f} s.</p>
<h2>Candidates (screen: training residual a first step removes; gain and score on held-out windows)</h2>
<table><tr><th>candidate</th><th>screen</th><th>held-out gain</th><th>score</th><th>parameters</th></tr>
{''.join(rows)}</table><h2>Identifiable from this recording</h2><ul>{ident}</ul>{imgs}</body></html>
"""


def write(d: Diagnosis, out: pathlib.Path, *, source: str) -> dict:
    """Write ``diagnosis.json``, ``report.html`` and ``model.json`` into the folder ``out``; returns the summary."""
    from hyq_mj.engine.effects import save

    data = summary(d, source=source)
    (out / "diagnosis.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    (out / "report.html").write_text(page(d, data), encoding="utf-8")
    save(out / "model.json", d.effects, extra={"verdict": d.verdict, "recording": source})
    return data
