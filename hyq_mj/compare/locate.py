"""Where a replay departs from its recording: per channel, per window, per operating condition and per equation,
always against the noise floor.

``locate(replay)`` judges:

- each channel's residual (measured minus predicted) over the noise floor's std, window by window: its RMS ratio
  (1 is a model at the noise floor) against ``Thresholds`` for angles, chamber and supply pressures;
- each equation's residual (``equations``) on the measured signals, window by window, over the RMS that noise at
  the floor leaves in it: the equation evaluated on the replay's prediction with synthetic noise at the floor
  (quantised angles, white pressure noise; two draws) less the same on the noise-free prediction;
- the operating conditions (``conditions``) the residuals concentrate in, and maps over them;
- sensor consistency (``consistency``): ``resid``'s whiteness and cross-correlation tests, and the delay between
  commands and sensors.

A window is flagged where a channel or an equation exceeds its threshold; each flagged window lists its channels,
equations and conditions. ``findings`` sums them up: which equation fails (naming the joint and chamber and the law
behind it), in which windows, and the delay. The thresholds were tuned on one set of simulated recordings and are
reported on another (``hyq_mj.compare.tuning``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hyq_mj.compare import equations as eq
from hyq_mj.compare.conditions import Conditions, bins, conditions
from hyq_mj.compare.consistency import Correlation, DelayScan, correlations, delay_scan
from hyq_mj.compare.blas import one_thread
from hyq_mj.compare.inverse import Mechanics, inverse_dynamics, inverse_model
from hyq_mj.compare.replay import Replay
from hyq_mj.compare.signals import SMOOTHING, smooth, spool_history, window_samples
from hyq_mj.compare.windows import Windows
from hyq_mj.engine.pack import Row, build_row
from hyq_mj.leg.scenes import CONTROL_TIMESTEP

MARGIN = 11  # samples of a window's own trajectory kept on each side of its evaluated part for the filter
NOISE_DRAWS = 2  # synthetic noise draws for each equation's noise reference
POSITION_BINS = 8
SUPPLY_BINS = 6


@dataclasses.dataclass(frozen=True)
class Thresholds:
    """When a window is flagged, and when a delay is reported.

    Attributes:
      angle, pressure, supply: a channel's window RMS over its noise std above this is flagged.
      equation: an equation's window RMS over its noise-floor RMS above this is flagged.
      delay_gain: the delay scan's gain (continuity cost at zero lag over that at the best lag) above this, with
        the best lag at least ``min_delay``, is reported as a sensor delay.
      min_delay: s.
    """

    angle: float
    pressure: float
    supply: float
    equation: float
    delay_gain: float
    min_delay: float = 1.5e-3


THRESHOLDS = Thresholds(angle=2.63, pressure=1.41, supply=1.40, equation=1.68, delay_gain=1.20)
"""The thresholds ``python -m hyq_mj.compare.tuning`` chose on its tuning recordings (each kind's largest ratio
where nothing was hidden, times 1.2; see there); on its separate evaluation recordings they flagged none of 128
clean windows and none of 3504 null equation windows, and named the hidden leak, friction, load and delay in 8 of
8 recordings each."""


@dataclasses.dataclass(frozen=True)
class WindowFlag:
    """A window where the replay departs from the recording.

    Attributes:
      index: the window's index.
      start, end: its evaluated part, s.
      channels: flagged channel -> its RMS over the noise std.
      equations: flagged equation -> its RMS over the noise-floor RMS.
      conditions: the operating conditions over at least a tenth of the window -> their fraction of it.
    """

    index: int
    start: float
    end: float
    channels: dict[str, float]
    equations: dict[str, float]
    conditions: dict[str, float]


@dataclasses.dataclass(frozen=True)
class Finding:
    """One conclusion, in words and in parts.

    Attributes:
      kind: ``"equation"``, ``"channel"`` or ``"sensor_delay"``.
      name: the equation or channel (``"continuity_knee_A"``, ``"p_hip_B"``), or ``"sensor_delay"``.
      joint: ``"hip"``, ``"knee"`` or None (the supply, the sensors).
      chamber: ``"A"``, ``"B"`` or None.
      law: what the equation stands for (``equations.LAWS``), or a short description.
      windows: (start, end) s of the windows it was flagged in.
      ratio: the median flagged ratio (RMS over the noise floor's), or for a delay the scan's gain.
      value: the estimated delay, s, else None.
      text: one sentence.
    """

    kind: str
    name: str
    joint: str | None
    chamber: str | None
    law: str
    windows: tuple[tuple[float, float], ...]
    ratio: float
    value: float | None
    text: str


@dataclasses.dataclass(frozen=True)
class Location:
    """Everything ``locate`` found (see the module's docstring).

    Attributes:
      replay: the replay judged.
      thresholds: the thresholds used.
      nrmse: channel -> the replay's NRMSE (RMS residual over the channel's std).
      floor_nrmse: channel -> the noise floor's NRMSE (``NoiseFloor.nrmse``).
      channel_ratio: (K, C) per window and channel, RMS(residual) / noise std.
      equation_names: the E equations evaluated (none without measured pressures).
      equation_residual: (T, E) each equation's residual on the measured signals (NaN where not predicted).
      equation_noise: (T, E) the same with synthetic noise at the floor on the prediction (one draw).
      equation_level: (E,) each equation's residual RMS at the noise floor (``_noise_levels``).
      equation_ratio: (K, E) per window, RMS(equation_residual) / equation_level.
      conditions: the operating conditions.
      condition_map: condition -> signal (channel or equation) -> (inside, outside) RMS ratios and the fraction.
      position_map: joint -> {"edges": (bins + 1,) rad, signal -> (bins,) RMS ratios}.
      supply_map: {"edges": Pa, signal -> ratios}, or None.
      correlations: ``resid``'s tests per channel.
      delay: the delay scan, or None without measured pressures.
      flagged: the flagged windows, in time order.
      findings: the conclusions.
    """

    replay: Replay
    thresholds: Thresholds
    nrmse: dict[str, float]
    floor_nrmse: dict[str, float]
    channel_ratio: np.ndarray
    equation_names: tuple[str, ...]
    equation_residual: np.ndarray
    equation_noise: np.ndarray
    equation_level: np.ndarray
    equation_ratio: np.ndarray
    conditions: Conditions
    condition_map: dict[str, dict[str, dict[str, float]]]
    position_map: dict[str, dict[str, object]]
    supply_map: dict[str, object] | None
    correlations: list[Correlation]
    delay: DelayScan | None
    flagged: list[WindowFlag]
    findings: list[Finding]


def _rms(x: np.ndarray) -> float:
    """The RMS of the finite values of ``x``, NaN if none."""
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def _noisy(replay: Replay, k: int, sl: slice, rng: np.random.Generator) -> eq.Motion:
    """Window ``k``'s predicted motion over trajectory indices ``sl`` with noise at the floor."""
    obs, traj = replay.observations, replay.trajectory
    grid = obs.floor.encoder
    q = traj.q[k, sl]
    offset = np.array(grid.offset) * grid.step
    q = np.round((q - offset) / grid.step) * grid.step + offset
    sigma = dict(zip(obs.names, obs.sigma))
    p = traj.pressures[k, sl].copy()
    if obs.has_pressures:
        for j, joint in enumerate(("hip", "knee")):
            for c, chamber in enumerate(("A", "B")):
                p[:, j, c] += rng.normal(0.0, sigma[f"p_{joint}_{chamber}"], p.shape[0])
    ps = traj.supply_pressure[k, sl].copy()
    if obs.has_supply:
        ps += rng.normal(0.0, sigma["p_supply"], ps.shape[0])
    return eq.Motion(q=q, pressures=p, supply=ps, spool=traj.spool[k, sl])


def _equations(replay: Replay, row: Row, mechanics: Mechanics, spool: np.ndarray
               ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, eq.Prepared]:
    """(names, the measured residuals (T, E) (NaN where not predicted), the noise references (T, E, draws), the
    measured motion prepared)."""
    rec, wins, traj = replay.observations.recording, replay.windows, replay.trajectory
    supply = rec.supply_pressure
    has_supply = supply is not None
    if supply is None:
        supply = _filled(traj.supply_pressure, wins, len(rec))
    measured = eq.Motion(q=np.asarray(rec.q), pressures=np.asarray(rec.pressures), supply=np.asarray(supply),
                         spool=spool)
    prep = eq.prepare(measured, row, mechanics)
    flows = eq.valve_flows(prep)
    e_meas = {**eq.torque_balance(prep), **eq.continuity(prep, flows)}
    if has_supply:
        e_meas[eq.SUPPLY] = eq.supply_balance(prep, flows)
    names = tuple(e_meas)
    n = len(rec)
    resid = np.full((n, len(names)), np.nan)
    noise = np.full((n, len(names), NOISE_DRAWS), np.nan)
    rng = np.random.default_rng(0)
    for k in range(len(wins)):
        ev = wins.evaluated(k)
        lo = max(0, wins.head - MARGIN)
        hi = min(traj.nstep, wins.head + (ev.stop - ev.start) + MARGIN)
        seg = slice(lo, hi)
        inner = slice(wins.head - lo, wins.head - lo + ev.stop - ev.start)
        pred_motion = eq.Motion(q=traj.q[k, seg], pressures=traj.pressures[k, seg],
                                supply=traj.supply_pressure[k, seg], spool=traj.spool[k, seg])
        e_pred = eq.residuals(pred_motion, row, mechanics, supply_measured=has_supply)
        for d in range(NOISE_DRAWS):
            e_noise = eq.residuals(_noisy(replay, k, seg, rng), row, mechanics, supply_measured=has_supply)
            noise[ev, :, d] = np.column_stack([e_noise[m][inner] - e_pred[m][inner] for m in names])
        resid[ev] = np.column_stack([e_meas[m][ev] for m in names])
    edge = window_samples(SMOOTHING) // 2 + 2  # the filter's ends and the last acceleration are not judged
    resid[:edge] = resid[n - edge :] = np.nan
    return names, resid, noise, prep


def _noise_levels(noise: np.ndarray) -> np.ndarray:
    """(E,) each equation's noise level: the RMS of its noise references (T, E, draws) over the samples where
    they are not zero (the torque balance leaves nothing where the model lets the seal stick, whatever the
    noise), at least 1e-300."""
    out = np.empty(noise.shape[1])
    for m in range(noise.shape[1]):
        values = noise[:, m, :]
        values = values[np.isfinite(values) & (values != 0)]
        out[m] = max(float(np.sqrt(np.mean(values * values))) if values.size else 0.0, 1e-300)
    return out


def _filled(values: np.ndarray, wins: Windows, n: int) -> np.ndarray:
    """A (n,) series from the windows' simulated values (K, steps), each sample from the window that evaluates it,
    the first head from the first window."""
    out = np.empty(n)
    out[: wins.head + 1] = values[0, 0]
    for k in range(len(wins)):
        ev = wins.evaluated(k)
        out[ev] = values[k, wins.head : wins.head + ev.stop - ev.start]
    return out


def locate(replay: Replay, *, thresholds: Thresholds = THRESHOLDS) -> Location:
    """Judge ``replay`` against its recording's noise floor (see the module's docstring)."""
    with one_thread():
        return _locate(replay, thresholds)


def _locate(replay: Replay, thresholds: Thresholds) -> Location:
    obs, wins = replay.observations, replay.windows
    rec = obs.recording
    row = build_row(replay.params, (), closed_lengths=np.zeros(2), substep=CONTROL_TIMESTEP)
    row = dataclasses.replace(row, packed=_packed_with_effects(replay))
    payload = sum(e.payload() for e in replay.effects)
    mechanics = inverse_model(replay.scene, replay.params, payload)
    spool, _ = spool_history(rec.u, replay.params.valves)
    z = replay.residual / obs.sigma
    k_count = len(wins)
    channel_ratio = np.array([[_rms(z[wins.evaluated(k), c]) for c in range(len(obs.names))]
                              for k in range(k_count)])
    kinds = [thresholds.angle if n.startswith("q_") else thresholds.supply if n == "p_supply"
             else thresholds.pressure for n in obs.names]
    if obs.has_pressures:
        names, e_resid, e_noise, prep = _equations(replay, row, mechanics, spool)
        level = _noise_levels(e_noise)
        equation_ratio = np.array([[_rms(e_resid[wins.evaluated(k), m]) / level[m] for m in range(len(names))]
                                   for k in range(k_count)])
        lever = prep.lever
        mask = replay.prediction.mask
        delay = delay_scan(prep, {n: level[m] for m, n in enumerate(names) if n.startswith("continuity")}, mask)
    else:
        names, e_resid, e_noise = (), np.zeros((len(rec), 0)), np.zeros((len(rec), 0, 1))
        equation_ratio = np.zeros((k_count, 0))
        level = np.zeros(0)
        lever = _lever_only(replay, mechanics)
        delay = None
    conds = conditions(rec, replay.params, spool, lever,
                       pressures=None if obs.has_pressures else _pred_pressures(replay),
                       supply=None if obs.has_supply else _filled(replay.trajectory.supply_pressure, wins, len(rec)))
    flagged = []
    bounds = wins.bounds(rec.time)
    for k in range(k_count):
        ch = {n: float(channel_ratio[k, c]) for c, n in enumerate(obs.names) if channel_ratio[k, c] > kinds[c]}
        eqs = {n: float(equation_ratio[k, m]) for m, n in enumerate(names)
               if equation_ratio[k, m] > thresholds.equation}
        if ch or eqs:
            flagged.append(WindowFlag(index=k, start=float(bounds[k, 0]), end=float(bounds[k, 1]), channels=ch,
                                      equations=eqs, conditions=conds.present(wins.evaluated(k))))
    noise_series = e_noise[:, :, 0] if e_noise.shape[1] else np.zeros((len(rec), 0))
    signals = {n: z[:, c] for c, n in enumerate(obs.names)}
    for m, n in enumerate(names):
        signals[n] = e_resid[:, m] / level[m]
    condition_map = _condition_map(conds, signals)
    position_map = {joint: _binned(conds.position[:, j], POSITION_BINS, signals)
                    for j, joint in enumerate(("hip", "knee"))}
    supply_map = None if conds.supply is None else _binned(conds.supply, SUPPLY_BINS, signals)
    corr = correlations(replay.residual, obs.names, np.asarray(rec.u), wins)
    location = Location(
        replay=replay, thresholds=thresholds, nrmse=replay.nrmse(),
        floor_nrmse={n: obs.floor.channel(n).nrmse for n in obs.names}, channel_ratio=channel_ratio,
        equation_names=names, equation_residual=e_resid, equation_noise=noise_series, equation_level=level,
        equation_ratio=equation_ratio, conditions=conds, condition_map=condition_map, position_map=position_map,
        supply_map=supply_map, correlations=corr, delay=delay, flagged=flagged, findings=[])
    return dataclasses.replace(location, findings=findings(location))


def _packed_with_effects(replay: Replay) -> np.ndarray:
    """The kernel row of the replayed model with its effects' columns (chamber-to-tank leakage)."""
    nominal = replay.params
    row = build_row(nominal, (), closed_lengths=np.zeros(2), substep=CONTROL_TIMESTEP)
    packed = row.packed.copy()
    for effect in replay.effects:
        effect.pack(packed)
    return packed


def _pred_pressures(replay: Replay) -> np.ndarray:
    """(T, 2, 2) the replay's predicted chamber pressures, Pa (the first head from the first window)."""
    wins, traj = replay.windows, replay.trajectory
    flat = traj.pressures.reshape(traj.nsim, traj.nstep, 4)
    return np.stack([_filled(flat[:, :, i], wins, wins.total) for i in range(4)], axis=1).reshape(-1, 2, 2)


def _lever_only(replay: Replay, mechanics: Mechanics) -> np.ndarray:
    """(T, 2) the lever arms at the recording's smoothed angles, m/rad."""
    q = smooth(replay.observations.recording.q)
    return inverse_dynamics(mechanics, q, np.zeros_like(q), np.zeros_like(q))[1]


def _condition_map(conds: Conditions, signals: dict[str, np.ndarray]) -> dict[str, dict[str, dict[str, float]]]:
    """condition -> signal -> RMS of the (noise-scaled) signal inside and outside the condition, and the share of
    samples inside."""
    out = {}
    for name, mask in conds.masks.items():
        entry = {}
        for sname, values in signals.items():
            ok = np.isfinite(values)
            inside, outside = values[ok & mask], values[ok & ~mask]
            entry[sname] = {"inside": _rms(inside) if inside.size else math.nan,
                            "outside": _rms(outside) if outside.size else math.nan,
                            "fraction": float(np.mean(mask[ok])) if ok.any() else 0.0}
        out[name] = entry
    return out


def _binned(values: np.ndarray, count: int, signals: dict[str, np.ndarray]) -> dict[str, object]:
    """The RMS of every (noise-scaled) signal in ``count`` equal bins of ``values`` (T,)."""
    edges, index = bins(values, count)
    out: dict[str, object] = {"edges": edges}
    for sname, series in signals.items():
        out[sname] = np.array([_rms(series[index == b]) if np.any(index == b) else math.nan for b in range(count)])
    return out


def _parts(name: str) -> tuple[str | None, str | None]:
    """(joint, chamber) named in an equation or channel name."""
    joint = "hip" if "hip" in name else "knee" if "knee" in name else None
    chamber = None
    if name.endswith("_A") or name.endswith("_B"):
        chamber = name[-1]
    return joint, chamber


def findings(location: Location) -> list[Finding]:
    """The conclusions of ``location``: each equation flagged in any window (worst first), each channel flagged
    where no equation of its joint is, and a sensor delay."""
    out = []
    flagged = location.flagged
    by_equation: dict[str, list[tuple[WindowFlag, float]]] = {}
    by_channel: dict[str, list[tuple[WindowFlag, float]]] = {}
    for w in flagged:
        for n, r in w.equations.items():
            by_equation.setdefault(n, []).append((w, r))
        for n, r in w.channels.items():
            by_channel.setdefault(n, []).append((w, r))
    total = len(location.replay.windows)
    for n, hits in sorted(by_equation.items(), key=lambda item: -len(item[1])):
        joint, chamber = _parts(n)
        ratio = float(np.median([r for _, r in hits]))
        where = ("the supply" if joint is None else f"the {joint}" + (f" chamber {chamber}" if chamber else ""))
        text = (f"{eq.LAWS[n]}: {n} fails in {len(hits)} of {total} windows (median {ratio:.1f}x its noise "
                f"floor), at {where}")
        out.append(Finding(kind="equation", name=n, joint=joint, chamber=chamber, law=eq.LAWS[n],
                           windows=tuple((w.start, w.end) for w, _ in hits), ratio=ratio, value=None, text=text))
    for n, hits in sorted(by_channel.items(), key=lambda item: -len(item[1])):
        joint, chamber = _parts(n)
        ratio = float(np.median([r for _, r in hits]))
        text = (f"channel {n} departs in {len(hits)} of {total} windows (median {ratio:.1f}x its noise floor)")
        out.append(Finding(kind="channel", name=n, joint=joint, chamber=chamber, law="replay residual",
                           windows=tuple((w.start, w.end) for w, _ in hits), ratio=ratio, value=None, text=text))
    scan, th = location.delay, location.thresholds
    if scan is not None and scan.gain > th.delay_gain and abs(scan.delay) >= th.min_delay:
        side = "lag" if scan.delay > 0 else "lead"
        text = (f"sensor consistency: the sensors {side} the commands by {abs(scan.delay) * 1e3:.1f} ms (the "
                f"chambers' continuity fits {scan.gain:.1f}x better at that lag than at none)")
        out.append(Finding(kind="sensor_delay", name="sensor_delay", joint=None, chamber=None,
                           law="sensor consistency (timing of the sensors against the commands)", windows=(),
                           ratio=scan.gain, value=scan.delay, text=text))
    return out
