"""The diagnosis of one recording: replay, screen, fit, select (``diagnose(recording)``)."""

from __future__ import annotations

import dataclasses
import time
from typing import Callable, Sequence

import numpy as np

from hyq_mj.compare.replay import Replay, replay
from hyq_mj.diagnose.candidates import PRESSURE_ONLY, Candidate, candidates
from hyq_mj.diagnose.fit import STEP, Fit, Windowset, fit
from hyq_mj.diagnose.select import Score, Thresholds, explains, ranked, score, significant, verdict
from hyq_mj.recordings.base import Recording

FIT_TOP = 4  # candidates fitted in full after the screen
PAIR_TOP = 2  # second effects tried by forward selection
MAX_TRAIN = 10  # training windows (evenly spread over the recording's even windows)
MAX_HELD = 12  # held-out windows (the odd ones, likewise)
MAX_SCREEN = 6  # training windows the screen runs on
PROBES = (1.0, 10.0)  # typical scales at which the screen probes each parameter


@dataclasses.dataclass(frozen=True)
class Options:
    """How a diagnosis runs.

    Attributes:
      names: the candidate effects (default all eleven).
      fit_top: candidates fitted in full after the linearised screen.
      pair_top: second candidates tried with the best one.
      max_train, max_held: the most training and held-out windows.
      evaluations: least-squares evaluations of a first fit (from the nominal start states).
      refine_top: the best first fits refitted from start states re-estimated under them.
      refit_evaluations: least-squares evaluations of such a refit.
      thresholds: the verdict's thresholds.
    """

    names: tuple[str, ...] | None = None
    fit_top: int = FIT_TOP
    pair_top: int = PAIR_TOP
    max_train: int = MAX_TRAIN
    max_held: int = MAX_HELD
    evaluations: int = 8
    refine_top: int = 2
    refit_evaluations: int = 6
    thresholds: Thresholds = Thresholds()


@dataclasses.dataclass(frozen=True)
class Tried:
    """One candidate: its linearised screen's predicted gain on the training windows, and its held-out score if it
    was fitted."""

    candidate: Candidate
    screen: float
    score: Score | None


@dataclasses.dataclass(frozen=True)
class Diagnosis:
    """The result of ``diagnose``.

    Attributes:
      recording: the recording.
      replay: its nominal multiple-shooting replay.
      train, held: the training and held-out windows.
      tried: every candidate, best screened first.
      ranking: the fitted candidates' scores, best first.
      selected: the final model's score (one effect or a pair), or None.
      verdict: ``"found"``, ``"none"`` or ``"unexplained"``.
      predicted: (2, K, n, C) the held-out windows predicted by the nominal and the final model.
      elapsed_s: wall time, s.
    """

    recording: Recording
    replay: Replay
    train: Windowset
    held: Windowset
    tried: tuple[Tried, ...]
    ranking: tuple[Score, ...]
    selected: Score | None
    verdict: str
    predicted: np.ndarray
    elapsed_s: float

    @property
    def angles_only(self) -> bool:
        return not self.replay.observations.has_pressures

    @property
    def effects(self):
        """The effect records of the verdict (empty unless ``found``)."""
        return self.selected.fit.effects if self.verdict == "found" and self.selected is not None else ()

    def nrmse(self, which: int) -> dict[str, float]:
        """Per channel, RMS(residual) / std(measured) over the held-out windows, nominal (0) or final (1) model."""
        obs = self.held.observed
        r = obs - self.predicted[which]
        spread = np.nanstd(self.replay.observations.values, axis=0)
        rms = np.sqrt(np.nanmean(r.reshape(-1, r.shape[-1]) ** 2, axis=0))
        return {n: float(v / s) if s > 0 else float("inf") for n, v, s in zip(self.replay.observations.names, rms,
                                                                              spread)}


def _spread(index: np.ndarray, most: int) -> np.ndarray:
    if index.size <= most:
        return index
    return index[np.unique(np.round(np.linspace(0, index.size - 1, most)).astype(int))]


def screen(train: Windowset, cands: Sequence[Candidate]) -> np.ndarray:
    """(len(cands),) the fraction of the training residual each candidate removes at its best of: one bounded
    Gauss-Newton step from the null value (from a finite difference of ``STEP`` scales), and probes at ``PROBES``
    typical scales from the null value, parameter by parameter (a large effect is far outside the linear range).
    Every candidate's rows are rows of one batch."""
    from hyq_mj.diagnose.candidates import model

    rows, owner = [()], []
    for i, c in enumerate(cands):
        for m in range(len(c.keys)):
            for size in (STEP,) + PROBES:
                v = c.null.copy()
                h = size * c.scale[m]
                v[m] = min(v[m] + h, c.upper[m]) if v[m] + h <= c.upper[m] or v[m] - h < c.lower[m] \
                    else v[m] - h
                rows.append(model([(c, v)]))
                owner.append((i, m, size, v[m] - c.null[m]))
    res = train.residuals(train.predict(rows)).reshape(len(rows), -1)
    r0 = res[0]
    s0 = float(r0 @ r0)
    out = np.zeros(len(cands))
    if s0 <= 0:
        return out
    for i, c in enumerate(cands):
        mine = [(k, size, h) for k, (j, m, size, h) in enumerate(owner) if j == i]
        cols = [(k, h) for k, size, h in mine if size == STEP]
        jac = np.column_stack([(res[1 + k] - r0) / h for k, h in cols])
        step = -np.linalg.lstsq(jac, r0, rcond=None)[0]
        step = np.clip(c.null + step, c.lower, c.upper) - c.null
        after = [float(np.sum((r0 + jac @ step) ** 2))] + [float(res[1 + k] @ res[1 + k]) for k, _, _ in mine]
        out[i] = max(0.0, (s0 - min(after)) / s0)
    return out


def diagnose(recording: Recording, *, options: Options = Options(),
             progress: Callable[[str], None] | None = None) -> Diagnosis:
    """Diagnose ``recording``: which of the candidate effects the nominal model lacks (see ``select``)."""
    t0 = time.perf_counter()
    say = progress or (lambda message: None)
    cands = candidates(options.names)
    say("replaying")
    base = replay(recording)
    k = np.arange(len(base.windows))
    if k.size < 2:
        raise ValueError(f"the recording is {recording.duration:.2f} s long: a diagnosis needs at least two replay "
                         "windows (about 0.75 s)")
    train = Windowset.of(base, _spread(k[0::2], options.max_train))
    held = Windowset.of(base, _spread(k[1::2], options.max_held))
    say("screening")
    gains = screen(Windowset.of(base, _spread(train.index, MAX_SCREEN)), cands)
    order = np.argsort(-gains, kind="stable")
    fits: list[Fit] = []
    for c in [cands[i] for i in order[: options.fit_top]]:
        say(f"fitting {c.label}")
        fits.append(fit(train, [c], max_evaluations=options.evaluations))
    first_pass = ranked(score(held, fits))
    refined: list[Score] = []
    held0 = held.restarted(())  # the nominal model judged from start states estimated as often as the others'
    starts: dict[str, Windowset] = {}
    for s in first_pass[: options.refine_top]:
        say(f"refitting {s.fit.label} from its own start states")
        again, own_train = _refit(train, s.fit.candidates, s.fit.values, s.fit.effects, options)
        own_held = held.restarted(again.effects)
        refined.append(score(held0, [again], restarted=[own_held])[0])
        starts[again.label] = own_train
    scores = ranked(refined) + [s for s in first_pass if s.fit.label not in {r.fit.label for r in refined}]
    by_label = {s.fit.label: s for s in scores}
    tried = tuple(Tried(cands[i], float(gains[i]), by_label.get(cands[i].label)) for i in order)
    best = scores[0] if scores else None
    final = best
    if best is not None and significant(best, options.thresholds):
        first = best.fit
        for s in scores[1 : 1 + options.pair_top]:
            second = s.fit.candidates[0]
            if set(second.keys) & set(first.candidates[0].keys):
                continue
            say(f"fitting {first.label} + {second.label}")
            pair, _ = _refit(starts[first.label], (first.candidates[0], second), (first.values[0], s.fit.values[0]),
                             None, options)
            judged = score(held0, [pair], restarted=[held.restarted(pair.effects)])[0]
            further = (final.after - judged.after) / final.after if final.after > 0 else 0.0
            if judged.score > final.score and further >= options.thresholds.pair:
                final = judged
                break
    answer = verdict(best, final, options.thresholds)
    model = final.fit.effects if final is not None else ()
    own = held.restarted(model) if model else held
    predicted = np.concatenate([held0.predict([()]), own.predict([model])])
    return Diagnosis(recording=recording, replay=base, train=train, held=held, tried=tried, ranking=tuple(scores),
                     selected=final, verdict=answer, predicted=predicted, elapsed_s=time.perf_counter() - t0)


def _refit(train: Windowset, cands: Sequence[Candidate], values: Sequence[np.ndarray], effects, options: Options
           ) -> tuple[Fit, Windowset]:
    """Alternate the start states and the parameters: restart ``train`` under the model (``effects``, or that of
    ``values`` when None), refit from ``values``; returns the fit and the restarted windows."""
    from hyq_mj.diagnose.candidates import model

    own = train.restarted(model(zip(cands, values)) if effects is None else effects)
    again = fit(own, cands, start=values, max_evaluations=options.refit_evaluations)
    return again, own


def identifiable(diagnosis: Diagnosis) -> dict[str, str]:
    """Per candidate effect, how well this recording identifies it (angles only leaves the oil's effects weak)."""
    out = {}
    for t in diagnosis.tried:
        name = t.candidate.name
        if diagnosis.angles_only and name in PRESSURE_ONLY:
            out[name] = "weak: acts on the oil first and no pressures are recorded"
        else:
            out.setdefault(name, "identifiable")
    return out
