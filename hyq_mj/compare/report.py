"""``comparison.json`` and ``report.html``: what ``locate`` found, written down."""

from __future__ import annotations

import base64
import html
import json
import math
import pathlib
from typing import Callable

import numpy as np

from hyq_mj.compare import equations as eq
from hyq_mj.compare import figures
from hyq_mj.compare.locate import Location
from hyq_mj.compare.replay import Prediction, nrmse
from hyq_mj.recordings.base import thaw


def _number(x: object) -> object:
    """JSON-safe: NaN and infinities as None, numpy scalars as Python numbers."""
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def _clean(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_clean(v) for v in value.tolist()]
    return _number(value)


def document(location: Location, baselines: dict[str, Prediction]) -> dict:
    """The JSON-ready comparison: recording, model, replay, noise floor, NRMSE, flagged windows, equations,
    conditions, sensor consistency, findings."""
    replay = location.replay
    obs, wins = replay.observations, replay.windows
    rec, meta = obs.recording, obs.recording.metadata
    ratio = {n: location.nrmse[n] / location.floor_nrmse[n] if location.floor_nrmse[n] > 0 else None
             for n in obs.names}
    equations = {}
    for m, n in enumerate(location.equation_names):
        flagged = [w for w in location.flagged if n in w.equations]
        equations[n] = {"unit": eq.UNITS[n], "law": eq.LAWS[n], "noise_level": location.equation_level[m],
                        "windows_flagged": len(flagged),
                        "median_ratio": float(np.median(location.equation_ratio[:, m])),
                        "max_ratio": float(np.max(location.equation_ratio[:, m]))}
    scan = location.delay
    doc = {
        "recording": {"source": meta.source, "format": meta.format, "samples": len(rec), "duration_s": rec.duration,
                      "scene": meta.scene, "controller": meta.controller, "notes": list(meta.notes),
                      "channels": list(obs.names)},
        "model": {"scene": replay.scene, "effects": [e.as_dict() for e in replay.effects]},
        "replay": {"method": "multiple shooting", "window_s": wins.length * 1e-3, "head_s": wins.head * 1e-3,
                   "windows": len(wins), "start_estimate": replay.starts.method, "fitted": list(replay.starts.free),
                   "head_cost_median": None if replay.starts.cost is None else float(np.median(replay.starts.cost))},
        "noise_floor": obs.floor.as_dict(),
        "nrmse": location.nrmse,
        "nrmse_floor": location.floor_nrmse,
        "nrmse_over_floor": ratio,
        "baselines": {k: nrmse(obs, p) for k, p in baselines.items()},
        "thresholds": {"angle": location.thresholds.angle, "pressure": location.thresholds.pressure,
                       "supply": location.thresholds.supply, "equation": location.thresholds.equation,
                       "delay_gain": location.thresholds.delay_gain, "min_delay_s": location.thresholds.min_delay},
        "flagged_windows": [{"index": w.index, "start": w.start, "end": w.end, "channels": w.channels,
                             "equations": w.equations, "conditions": w.conditions} for w in location.flagged],
        "windows": {"bounds_s": wins.bounds(rec.time), "channel_ratio": dict(zip(obs.names,
                                                                               location.channel_ratio.T)),
                    "equation_ratio": dict(zip(location.equation_names, location.equation_ratio.T))},
        "equations": equations,
        "conditions": location.condition_map,
        "position_maps": location.position_map,
        "supply_map": location.supply_map,
        "sensor_consistency": {
            "delay_s": None if scan is None else scan.delay, "delay_gain": None if scan is None else scan.gain,
            "delay_reported": any(f.kind == "sensor_delay" for f in location.findings),
            "resid": {c.channel: {"white": c.white, "whiteness_bound": c.whiteness_bound,
                                  "max_autocorrelation": float(np.max(np.abs(c.autocorrelation))),
                                  "independent": c.independent,
                                  "max_cross_correlation": {k: float(np.max(np.abs(v))) for k, v in c.cross.items()},
                                  "cross_bound": c.cross_bound, "worst_lag_s": c.worst_lag}
                      for c in location.correlations}},
        "findings": [{"kind": f.kind, "name": f.name, "joint": f.joint, "chamber": f.chamber, "law": f.law,
                      "windows": [list(w) for w in f.windows], "ratio": f.ratio, "value": f.value, "text": f.text}
                     for f in location.findings],
        "metadata": {"gains": thaw(meta.gains), "sensors": list(meta.sensors)},
    }
    return _clean(doc)


def _img(data: bytes | None, alt: str) -> str:
    if data is None:
        return ""
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(data).decode()}">'


def _table(head: list[str], rows: list[list[object]]) -> str:
    def cell(x: object) -> str:
        if isinstance(x, float):
            return f"{x:.3g}" if math.isfinite(x) else "—"
        return html.escape(str(x))

    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{cell(x)}</td>" for x in r) + "</tr>" for r in rows]
    return "\n".join(out) + "</table>"


CSS = """body{font-family:sans-serif;max-width:1150px;margin:1em auto;color:#222}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;font-size:13px}
th{background:#eee}img{max-width:100%}h2{border-bottom:1px solid #ccc;margin-top:1.5em}.ok{color:#070}
.bad{color:#a00}"""


def html_report(location: Location, baselines: dict[str, Prediction], doc: dict,
                progress: Callable[[int], None] | None = None) -> str:
    """The self-contained report (figures embedded as base64 PNG)."""
    obs = location.replay.observations
    step = progress or (lambda n: None)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>comparison: "
             f"{html.escape(doc['recording']['source'])}</title><style>{CSS}</style></head><body>",
             f"<h1>Simulation against recording</h1><p>{html.escape(doc['recording']['source'])}: "
             f"{doc['recording']['samples']} samples, {doc['recording']['duration_s']:.3f} s; replayed by multiple "
             f"shooting in {doc['replay']['windows']} windows of {doc['replay']['window_s']:g} s, each start state "
             f"fitted to a head of {doc['replay']['head_s']:g} s.</p>"]
    findings = location.findings
    parts.append("<h2>Findings</h2>")
    if findings:
        parts.append("<ul>" + "".join(f"<li>{html.escape(f.text)}</li>" for f in findings) + "</ul>")
    else:
        parts.append("<p class='ok'>No window departs from the recording beyond the noise floor.</p>")
    rows = []
    for n in obs.names:
        r = doc["nrmse_over_floor"][n]
        rows.append([n, location.nrmse[n], location.floor_nrmse[n], r if r is not None else math.nan,
                     *[doc["baselines"][k][n] for k in baselines]])
    parts.append("<h2>NRMSE per channel</h2>" + _table(
        ["channel", "replay NRMSE", "noise floor NRMSE", "replay / floor", *[f"{k} NRMSE" for k in baselines]], rows))
    parts.append(_img(figures.noise_floor(location, baselines), "noise floor"))
    step(1)
    parts.append("<h2>Residuals over time</h2>" + _img(figures.residuals_over_time(location), "residuals"))
    step(1)
    flagged = [[w.index, w.start, w.end, ", ".join(f"{k} {v:.1f}" for k, v in w.channels.items()),
                ", ".join(f"{k} {v:.1f}" for k, v in w.equations.items()),
                ", ".join(f"{k} {v:.0%}" for k, v in w.conditions.items())] for w in location.flagged]
    parts.append(f"<h2>Flagged windows ({len(flagged)} of {len(location.replay.windows)})</h2>")
    parts.append(_table(["window", "start (s)", "end (s)", "channels (× floor)", "equations (× floor)",
                         "conditions (share)"], flagged) if flagged else "<p class='ok'>none</p>")
    parts.append("<h2>Residuals per equation</h2>")
    eq_rows = [[n, d["law"], d["unit"], d["noise_level"], d["median_ratio"], d["max_ratio"], d["windows_flagged"]]
               for n, d in doc["equations"].items()]
    parts.append(_table(["equation", "law", "unit", "noise level", "median ratio", "max ratio", "windows flagged"],
                        eq_rows) if eq_rows else "<p>The recording has no chamber pressures: no equation checked.</p>")
    parts.append(_img(figures.equation_residuals(location), "equations"))
    step(1)
    parts.append("<h2>Operating conditions</h2>" + _img(figures.condition_map(location), "conditions"))
    step(1)
    parts.append("<h2>The worst windows</h2>" + _img(figures.worst_windows(location), "worst windows"))
    step(1)
    sc = doc["sensor_consistency"]
    parts.append("<h2>Sensor consistency</h2>")
    if sc["delay_s"] is not None:
        verdict = "reported" if sc["delay_reported"] else "not significant"
        parts.append(f"<p>Delay scan of the chambers' continuity: best lag {sc['delay_s'] * 1e3:.2f} ms, fitting "
                     f"{sc['delay_gain']:.2f}× better than no lag ({verdict}).</p>")
    parts.append(_table(["channel", "white", "max |autocorr.|", "bound", "independent of inputs",
                         "max |cross-corr.| hip / knee", "lag of max (s) hip / knee"],
                        [[c, d["white"], d["max_autocorrelation"], d["whiteness_bound"], d["independent"],
                          " / ".join(f"{v:.3f}" for v in d["max_cross_correlation"].values()),
                          " / ".join(f"{v:.3f}" for v in d["worst_lag_s"].values())]
                         for c, d in sc["resid"].items()]))
    parts.append("<h2>Noise floor</h2>" + _table(
        ["channel", "std", "unit", "method"],
        [[c, d["std"], d["unit"], d["method"]] for c, d in doc["noise_floor"]["channels"].items()]))
    parts.append("</body></html>")
    return "\n".join(parts)


def write(location: Location, out: pathlib.Path, baselines: dict[str, Prediction],
          progress: Callable[[int], None] | None = None) -> tuple[pathlib.Path, pathlib.Path]:
    """Write ``comparison.json`` and ``report.html`` into the folder ``out`` (which must exist)."""
    doc = document(location, baselines)
    json_path = out / "comparison.json"
    json_path.write_text(json.dumps(doc, indent=1, allow_nan=False), encoding="utf-8")
    html_path = out / "report.html"
    html_path.write_text(html_report(location, baselines, doc, progress), encoding="utf-8")
    return json_path, html_path
