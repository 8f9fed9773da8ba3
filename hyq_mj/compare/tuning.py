"""How ``locate.THRESHOLDS`` were chosen: on one set of simulated recordings, and reported on another.

``python -m hyq_mj.compare.tuning`` builds two disjoint sets of simulated recordings (``synthetic.simulated``):
the tuning set (seeds 10-13) and the evaluation set (seeds 20-23, other chambers, joints and magnitudes), each
with both excitations and five cases: clean, a leak from one chamber to tank, raised seal friction on one joint, an
external load on the foot for one second, a sensor delay. It replays and locates every recording and collects,
per window, the channel ratios and the equation ratios, marking which are *null* (nothing hidden there can move
them: every channel and equation of a clean recording; each equation an effect does not enter, e.g. the torque
balance under a leak or a delay, the continuity under a load, every equation outside a load's stretch) and which
are *targets* (the leaking chamber's continuity, the rubbing joint's torque balance, the torque balances during
the load, the delay).

Each threshold is the largest null ratio of its kind on the tuning set times ``MARGIN``; the delay gain likewise.
The printed table gives, on both sets, the share of null windows flagged (false alarms) and of target windows
flagged, and whether each delay was reported and how close its estimate was.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import pickle
import sys
from typing import Sequence

import numpy as np

from hyq_mj.compare.locate import Thresholds, locate
from hyq_mj.compare.replay import replay
from hyq_mj.compare.synthetic import Load, simulated
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.friction import Friction
from hyq_mj.engine.effects.leakage import ExternalLeakage
from hyq_mj.engine.effects.sensors import SensorDelay

MARGIN = 1.2  # each threshold: the largest null ratio on the tuning set times this
DURATION = 4.0  # s per recording
JOINTS = ("hip", "knee")


@dataclasses.dataclass(frozen=True)
class Case:
    """A simulated recording and what is hidden in it.

    Attributes:
      name: e.g. ``"leak knee A"``.
      excitation: ``"pulses"`` or ``"pid"``.
      seed: the recording's seed.
      effects: the hidden effects.
      load: the hidden load, or None.
      targets: the equations the hidden effect enters (empty for a clean recording or a delay).
      delay: the hidden sensor delay, s, or None.
    """

    name: str
    excitation: str
    seed: int
    effects: tuple[Effect, ...] = ()
    load: Load | None = None
    targets: tuple[str, ...] = ()
    delay: float | None = None


def cases(seeds: Sequence[int], *, rng_seed: int) -> list[Case]:
    """Five cases per seed and excitation, the effects' place and size drawn from ``rng_seed``."""
    rng = np.random.default_rng(rng_seed)
    out = []
    for seed in seeds:
        for excitation in ("pulses", "pid"):
            out.append(Case("clean", excitation, seed))
            j, c = int(rng.integers(2)), int(rng.integers(2))
            conductance = np.zeros((2, 2))
            conductance[j, c] = rng.uniform(1e-13, 3e-13)
            out.append(Case(f"leak {JOINTS[j]} {'AB'[c]}", excitation, seed,
                            effects=(ExternalLeakage(conductance=conductance.tolist()),),
                            targets=(f"continuity_{JOINTS[j]}_{'AB'[c]}",)))
            j = int(rng.integers(2))
            extra = np.zeros(2)
            extra[j] = rng.uniform(30.0, 60.0)
            out.append(Case(f"friction {JOINTS[j]}", excitation, seed,
                            effects=(Friction(coulomb=tuple(extra), static=tuple(1.5 * extra)),),
                            targets=(f"torque_{JOINTS[j]}",)))
            start = float(rng.uniform(1.0, 2.5))
            force = float(rng.uniform(20.0, 40.0)) * float(rng.choice([-1.0, 1.0]))
            out.append(Case("load", excitation, seed, load=Load(start, start + 1.0, (0.0, 0.0, force)),
                            targets=("torque_hip", "torque_knee")))
            delay = float(rng.uniform(0.003, 0.008))
            out.append(Case("delay", excitation, seed, effects=(SensorDelay(delay=delay),), delay=delay))
    return out


TUNING = tuple(cases(range(10, 14), rng_seed=1))
EVALUATION = tuple(cases(range(20, 24), rng_seed=2))


@dataclasses.dataclass(frozen=True)
class Result:
    """A case's window statistics.

    Attributes:
      case: the case.
      channels: (K, C) channel ratios; channel_names: their names.
      equations: (K, E) equation ratios; equation_names: their names.
      bounds: (K, 2) the windows' evaluated parts, s.
      delay: the delay scan's estimate, s; gain: its gain.
      first: the equation of the first (most often flagged) equation finding under the default thresholds, or
        None (re-scored for other thresholds by ``first_equation``).
    """

    case: Case
    channels: np.ndarray
    channel_names: tuple[str, ...]
    equations: np.ndarray
    equation_names: tuple[str, ...]
    bounds: np.ndarray
    delay: float
    gain: float
    first: str | None = None

    def first_equation(self, limit: float) -> str | None:
        """The equation flagged in the most windows above ``limit`` (ties: the larger median ratio), or None."""
        counts = np.sum(self.equations > limit, axis=0)
        if not counts.size or counts.max() == 0:
            return None
        best = np.flatnonzero(counts == counts.max())
        medians = [np.median(self.equations[self.equations[:, m] > limit, m]) for m in best]
        return self.equation_names[int(best[int(np.argmax(medians))])]

    def target_windows(self) -> np.ndarray:
        """(K,) the windows the hidden effect acts in (all, except for a load: those overlapping its stretch)."""
        load = self.case.load
        if load is None:
            return np.ones(len(self.bounds), dtype=bool)
        return (self.bounds[:, 1] >= load.start) & (self.bounds[:, 0] <= load.end)

    def null_equations(self) -> np.ndarray:
        """(K, E) the equation ratios nothing hidden can move."""
        out = np.ones(self.equations.shape, dtype=bool)
        if self.case.delay is not None:
            out[:, [n.startswith(("continuity", "supply")) for n in self.equation_names]] = False
        windows = self.target_windows()
        for m, n in enumerate(self.equation_names):
            if n in self.case.targets:
                out[windows, m] = False
        return out

    def target_equations(self) -> np.ndarray:
        """(K, E) the ratios the hidden effect should raise."""
        out = np.zeros(self.equations.shape, dtype=bool)
        windows = self.target_windows()
        for m, n in enumerate(self.equation_names):
            if n in self.case.targets:
                out[windows, m] = True
        return out


def evaluate(case: Case) -> Result:
    """Simulate, replay and locate ``case``."""
    recording = simulated(excitation=case.excitation, duration=DURATION, seed=case.seed, effects=case.effects,
                          load=case.load)
    location = locate(replay(recording))
    scan = location.delay
    first = next((f.name for f in location.findings if f.kind == "equation"), None)
    return Result(case=case, channels=location.channel_ratio, channel_names=location.replay.observations.names,
                  equations=location.equation_ratio, equation_names=location.equation_names,
                  bounds=location.replay.windows.bounds(recording.time), delay=scan.delay, gain=scan.gain,
                  first=first)


def _kind(channel: str) -> str:
    return "angle" if channel.startswith("q_") else "supply" if channel == "p_supply" else "pressure"


def null_maxima(results: Sequence[Result]) -> dict[str, float]:
    """The largest null ratio of each kind: angle, pressure, supply (clean recordings), equation, delay gain."""
    out = {"angle": 0.0, "pressure": 0.0, "supply": 0.0, "equation": 0.0, "delay_gain": 0.0}
    for r in results:
        if r.case.name == "clean":
            for c, n in enumerate(r.channel_names):
                out[_kind(n)] = max(out[_kind(n)], float(np.max(r.channels[:, c])))
        null = r.null_equations()
        if null.any():
            out["equation"] = max(out["equation"], float(np.max(r.equations[null])))
        if r.case.delay is None:
            out["delay_gain"] = max(out["delay_gain"], r.gain)
    return out


def choose(results: Sequence[Result], *, margin: float = MARGIN) -> Thresholds:
    """The thresholds from the tuning results: each kind's largest null ratio times ``margin``."""
    top = null_maxima(results)
    return Thresholds(angle=round(margin * top["angle"], 2), pressure=round(margin * top["pressure"], 2),
                      supply=round(margin * top["supply"], 2), equation=round(margin * top["equation"], 2),
                      delay_gain=round(margin * top["delay_gain"], 2))


def score(results: Sequence[Result], thresholds: Thresholds) -> dict[str, object]:
    """False alarms and localisation of ``thresholds`` on ``results``.

    - clean windows flagged: windows of clean recordings where any channel or equation is flagged;
    - null equation windows flagged: (window, equation) pairs nothing hidden can move, flagged;
    - per effect, named: the recordings whose most often flagged equation is the right one (the leaking
      chamber's continuity, the rubbing joint's torque balance, a torque balance for a load), or whose delay is
      reported within 0.5 ms; and the share of the effect's windows where its equation is flagged (for a load:
      the windows overlapping its stretch, either torque balance).
    """
    limits = {"angle": thresholds.angle, "pressure": thresholds.pressure, "supply": thresholds.supply}
    clean_windows = clean_flagged = 0
    null_total = null_flagged = 0
    named: dict[str, list[bool]] = {}
    share: dict[str, list[float]] = {}
    delays = []
    for r in results:
        if r.case.name == "clean":
            over = np.zeros(len(r.bounds), dtype=bool)
            for c, n in enumerate(r.channel_names):
                over |= r.channels[:, c] > limits[_kind(n)]
            over |= np.any(r.equations > thresholds.equation, axis=1)
            clean_windows += over.size
            clean_flagged += int(over.sum())
        null = r.null_equations()
        null_total += int(null.sum())
        null_flagged += int(np.sum(r.equations[null] > thresholds.equation))
        kind = r.case.name.split()[0]
        if r.case.targets:
            first = r.first_equation(thresholds.equation)
            named.setdefault(kind, []).append(first in r.case.targets)
            windows = r.target_windows()
            columns = [r.equation_names.index(n) for n in r.case.targets]
            hit = np.any(r.equations[windows][:, columns] > thresholds.equation, axis=1)
            share.setdefault(kind, []).append(float(np.mean(hit)))
        if r.case.delay is not None:
            reported = bool(r.gain > thresholds.delay_gain and abs(r.delay) >= thresholds.min_delay)
            named.setdefault("delay", []).append(reported and abs(r.delay - r.case.delay) < 5e-4)
            delays.append(round(abs(r.delay - r.case.delay) * 1e3, 3))
    return {"clean windows flagged": f"{clean_flagged}/{clean_windows}",
            "null equation windows flagged": f"{null_flagged}/{null_total}",
            "named (recordings)": {k: f"{sum(v)}/{len(v)}" for k, v in named.items()},
            "effect windows flagged (mean share)": {k: round(float(np.mean(v)), 3) for k, v in share.items()},
            "delay estimate errors (ms)": delays}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hyq_mj.compare.tuning", description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", help="also write the tuning and evaluation statistics to this file")
    parser.add_argument("--cache", help="a pickle of the cases' window statistics: read if it exists, else written")
    args = parser.parse_args(argv)
    if args.cache and pathlib.Path(args.cache).exists():
        tuned, held = pickle.loads(pathlib.Path(args.cache).read_bytes())
    else:
        tuned = [evaluate(c) for c in TUNING]
        held = [evaluate(c) for c in EVALUATION]
        if args.cache:
            pathlib.Path(args.cache).write_bytes(pickle.dumps((tuned, held)))
    thresholds = choose(tuned)
    out = {"null maxima (tuning)": null_maxima(tuned), "thresholds": dataclasses.asdict(thresholds),
           "tuning": score(tuned, thresholds), "evaluation": score(held, thresholds),
           "null maxima (evaluation)": null_maxima(held)}
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
