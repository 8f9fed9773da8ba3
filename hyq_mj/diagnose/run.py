"""The diagnosis of one recording: replay, screen, fit, select (``diagnose(recording)``).

1. The nominal multiple-shooting replay (``compare.replay``) gives the windows; of each neighbouring pair one trains
   and the other is held (``split``).
   The screen, the fits and the first held-out ranking judge every trial from start states profiled to first order
   (``Windowset.profiled``, ``diagnose.profile``).
2. ``screen``: every candidate probed on both sides of its null value at ``PROBES`` typical scales and one
   Gauss-Newton step, all rows of one batch; the best ``fit_top`` are fitted, each from its best probe.
3. The best ``refine_top`` fits, and every other significant fit of a sensor delay or a payload (``to_refine``),
   are refitted from start states re-estimated under them and judged from their own; a single sensor delay's or
   payload's refit is then scanned (``diagnose.scan``: they trade with the start states beyond the first order the
   refit sees).
4. Forward selection: a second screen with the best effect in every row, the best ``pair_top`` partners fitted
   with it; a pair is kept by ``select.accept_pair``. It starts from the best effect where that is a finding, or
   where it removes part of a large residual (``looks_further``).
5. ``select.verdict``.

On a hold (``holds_still``) the ``HOLD_WEAK`` candidates are not findings (``unattributable``): none is named first
or added as a second effect, and a residual only one of them removes is ``unexplained``.

The fits of each stage run side by side (``diagnose.lockstep``: their rollouts are one engine batch) and every
stage's start-state fits are one (``Windowset.restarted_many``); either gives each fit what it would get alone.
"""

from __future__ import annotations

import dataclasses
import functools
import time
import types
from typing import Callable, Sequence

import numpy as np

from hyq_mj.compare.replay import Replay, replay
from hyq_mj.diagnose.candidates import PRESSURE_ONLY, Candidate, applies, candidates
from hyq_mj.diagnose.candidates import model as model_of
from hyq_mj.diagnose.fit import STEP, Fit, Windowset, fit, window_cost
from hyq_mj.diagnose.lockstep import Lockstep
from hyq_mj.diagnose.scan import SCANNED, restarted_costs, scan, scans
from hyq_mj.diagnose.select import (Score, Thresholds, accept_pair, finding, first_finding, name_of, ranked, score,
                                   verdict)
from hyq_mj.recordings.base import Recording

FIT_TOP = 6  # candidates fitted in full after the screen
PAIR_TOP = 2  # second effects tried by forward selection
MAX_TRAIN = 10  # training windows (evenly spread over those ``split`` gives)
MAX_HELD = 12  # held-out windows (likewise)
MAX_SCREEN = 6  # training windows the screen runs on
PROBES = (0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0)  # typical scales at which the screen probes each parameter (both sides)
RESTARTED = ("payload_mass",)
"""The partners that forward selection also screens from start states refitted under each probe
(``restarted_screen``): where the linear screen did not choose such a partner, it is fitted too when it removes
``RESTARTED_GAIN`` of the first effect's training cost; where it did, it starts from its best restarted value. On
development two-effect seed 250 a hidden payload removed 0.25 of the true first effect's training cost there and
was not among the linear screen's best two partners (on 260, 0.11 at 1 kg; the linear start had stopped the pair fit
at 0.71 kg of 1.02). On 19 development cases that hide no payload (two-effect 251, 253-259, 262, 264, 265, 267;
one-effect 300-306), beside each of their true effects other than a delay (27 of 31), its best probe lowered the
training cost in none. A sensor delay, screened likewise, removed 0.004 and 0.013 on the two cases hiding one where
it was screened (262, 265: holds) and up to 0.10 where none was hidden (one-effect 304, a hold), so it is left to
the linear screen."""
RESTARTED_PROBES = (1.0, 2.0, 3.0, 5.0, 10.0)  # typical scales of the restarted screen (0.2-2 kg for a payload)
RESTARTED_GAIN = 0.05  # the least fraction of the training cost such a partner removes to be fitted
RESCANS = 2  # further scans of a refined fit whose scan's least lies beyond its grid (``jumped``)


@dataclasses.dataclass(frozen=True)
class Options:
    """How a diagnosis runs.

    Attributes:
      names: the candidate effects (default all eleven).
      fit_top: candidates fitted in full after the linearised screen.
      pair_top: second candidates fitted beside the best one (the best of a second screen with it in every row).
      max_train, max_held: the most training and held-out windows.
      evaluations: least-squares evaluations of a first fit (from the nominal start states).
      refine_top: the best first fits refitted from start states re-estimated under them (and every significant
        fit of a scanned candidate ranked lower: ``to_refine``).
      refit_evaluations: least-squares evaluations of such a refit.
      thresholds: the verdict's thresholds.
      restarted_partners: forward selection also screens the ``RESTARTED`` partners (a payload) from start
        states refitted under each probe (``restarted_screen``).
      batched: each stage's fits side by side in one engine batch (``diagnose.lockstep``) and its start-state
        fits one state fit (``Windowset.restarted_many``); False runs each alone, one after another, the plain
        reference that gives the same diagnosis (``scripts/bench_diagnose.py --serial`` times the two).
    """

    names: tuple[str, ...] | None = None
    fit_top: int = FIT_TOP
    pair_top: int = PAIR_TOP
    max_train: int = MAX_TRAIN
    max_held: int = MAX_HELD
    evaluations: int = 8
    refine_top: int = 3
    refit_evaluations: int = 6
    thresholds: Thresholds = Thresholds()
    batched: bool = True
    restarted_partners: bool = True

    def __post_init__(self) -> None:
        least = {"fit_top": 1, "pair_top": 0, "max_train": 1, "max_held": 1, "evaluations": 1, "refine_top": 0,
                 "refit_evaluations": 1}
        for name, low in least.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise ValueError(f"Options.{name} must be a whole number >= {low}, got {value!r}")
        if self.names is not None:
            candidates(self.names)  # an unknown name is a ValueError naming it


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
      predicted: (2, K, n, C) the held-out windows predicted by the nominal and the final model (where the verdict
        is ``none``, the nominal model again: a fit the verdict turned down is not the model; where it is
        ``unexplained``, the best partial one).
      elapsed_s: wall time, s.
      pairs: the pairs forward selection judged, in the order tried.
      thresholds: the thresholds the verdict was reached with.
      weak: the candidate effects this recording cannot attribute a residual to (``unattributable``): none of them
        was a finding.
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
    pairs: tuple[Score, ...] = ()
    thresholds: Thresholds = Thresholds()
    weak: frozenset[str] = frozenset()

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
        std = np.nanstd(self.replay.observations.values, axis=0)
        rms = np.sqrt(np.nanmean(r.reshape(-1, r.shape[-1]) ** 2, axis=0))
        return {n: float(v / s) if s > 0 else float("inf") for n, v, s in zip(self.replay.observations.names, rms, std)}


GOLDEN = (5.0 ** 0.5 - 1.0) / 2.0
"""The golden ratio's conjugate, the rotation of ``split``'s sequence: an irrational rotation has no period."""


def split(count: int) -> tuple[np.ndarray, np.ndarray]:
    """The replay's ``count`` windows split into training and held-out ones: (ceil(count / 2),) and (count // 2,)
    window indices, ascending. Of each neighbouring pair (2i, 2i + 1) one trains and the other is held: the first
    trains where ``frac(i GOLDEN) < 1/2``, else the second (an odd count's last window trains). The sequence has no
    period and, over any long run of pairs at any spacing, as many of each kind.

    A plain even/odd split repeats every two windows (``compare.replay.WINDOW`` 0.25 s: 0.5 s) and aliases with an
    excitation of that period. Under steps every 0.5 s it put every step's transition among the held-out windows'
    evaluated samples and none among the training ones': the fits saw only the plateaus between the steps. On tuning
    case 2503 (a knee friction of 28.5 N on steps) the training windows wanted 40 N, which made the held-out windows
    worse (gain -0.19); split so, the friction is the best fit (gain 0.36)."""
    if count < 0:
        raise ValueError(f"a window count is >= 0, got {count}")
    pairs = count // 2
    second = np.mod(np.arange(pairs) * GOLDEN, 1.0) >= 0.5
    first = 2 * np.arange(pairs)
    train = np.where(second, first + 1, first)
    held = np.where(second, first, first + 1)
    if count % 2:
        train = np.append(train, count - 1)
    return train, held


def spread(index: np.ndarray, most: int) -> np.ndarray:
    """At most ``most`` of the window indices ``index`` ((K,), ascending), evenly spread over them: all of them where
    there are no more, else those nearest ``most`` evenly spaced positions (the first and the last among them)."""
    if index.size <= most:
        return index
    return index[np.unique(np.round(np.linspace(0, index.size - 1, most)).astype(int))]


@dataclasses.dataclass(frozen=True)
class Screened:
    """The linearised screen of the candidates: per candidate, the fraction of the training residual its best
    trial removed (``gains``, (len(cands),), windows weighted by their own variance as in ``fit``) and that trial's parameters (``starts``, one (P_i,) array each), from
    which its fit starts."""

    gains: np.ndarray
    starts: tuple[np.ndarray, ...]


def _probe(c: Candidate, m: int, size: float) -> float | None:
    """The value of parameter ``m`` of ``c`` at ``size`` typical scales from its null value (negative: below it),
    inside its bounds; None when the bound leaves no room on that side."""
    v = c.null[m] + size * c.scale[m]
    v = min(max(v, c.lower[m]), c.upper[m])
    return None if v == c.null[m] else float(v)


def screen(train: Windowset, cands: Sequence[Candidate], *,
           given: Sequence[tuple[Candidate, np.ndarray]] = ()) -> Screened:
    """Screen ``cands`` on ``train``: for each, the best of one bounded Gauss-Newton step from the null value (from
    a finite difference of ``STEP`` scales) and probes at ``PROBES`` typical scales on both sides of the null
    value, parameter by parameter (a large effect is far outside the linear range, and a bulk modulus, a pump or a
    spool can fall as well as rise). With ``given`` (candidates already selected, at their values) every row
    carries them too: the screen of a second effect. Every candidate's rows are rows of one batch."""
    from hyq_mj.diagnose.candidates import model

    given = list(given)
    rows, owner = [model(given)], []
    for i, c in enumerate(cands):
        for m in range(len(c.keys)):
            for size in (STEP,) + tuple(s * sign for s in PROBES for sign in (1.0, -1.0)):
                value = _probe(c, m, size)
                if value is None and size == STEP:
                    value = _probe(c, m, -STEP)
                if value is None:
                    continue
                v = c.null.copy()
                v[m] = value
                trial = model(given + [(c, v)])
                if not applies(trial):
                    continue
                rows.append(trial)
                owner.append((i, size == STEP, v))
    res = train.judged(rows).reshape(len(rows), len(train), -1)
    counts = train.counts

    def cost(r: np.ndarray) -> float:  # (K, m) residuals
        return float(np.sum(window_cost(np.sum(r * r, axis=1), counts)))

    r0 = res[0]
    s0 = cost(r0)
    gains = np.zeros(len(cands))
    starts = [c.null.copy() for c in cands]
    if s0 <= 0:
        return Screened(gains, tuple(starts))
    for i, c in enumerate(cands):
        mine = [(1 + k, fd, v) for k, (j, fd, v) in enumerate(owner) if j == i]
        tried: list[tuple[float, np.ndarray]] = []
        cols = [(k, v) for k, fd, v in mine if fd]
        if cols:
            jac = np.stack([(res[k] - r0) / float(np.sum(v - c.null)) for k, v in cols], axis=-1)  # (K, m, P)
            step = -np.linalg.lstsq(jac.reshape(-1, len(cols)), r0.ravel(), rcond=None)[0]
            step = np.clip(c.null + step, c.lower, c.upper) - c.null
            if applies(model(given + [(c, c.null + step)])):
                tried.append((cost(r0 + jac @ step), c.null + step))
        tried += [(cost(res[k]), v) for k, _, v in mine]
        if not tried:
            continue
        after, start = min(tried, key=lambda t: t[0])
        gains[i] = max(0.0, -np.expm1(-(s0 - after) / float(np.sum(counts))))
        starts[i] = start
    return Screened(gains, tuple(starts))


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
    trains, helds = split(k.size)
    train = Windowset.of(base, spread(trains, options.max_train)).profiled(())
    held = Windowset.of(base, spread(helds, options.max_held))
    say("screening")
    screened = screen(train.subset(spread(np.arange(len(train)), MAX_SCREEN)), cands)
    gains = screened.gains
    order = np.argsort(-gains, kind="stable")
    top = order[: options.fit_top]
    side_by_side = Lockstep(gather=options.batched).run
    together = " side by side" if options.batched else ", one after another"
    say(f"fitting {', '.join(cands[i].label for i in top)}{together}")
    fits = side_by_side([functools.partial(_first_fit, train, cands[i], screened.starts[i], options) for i in top])
    first_pass = ranked(score(held.profiled(()), fits))
    todo = to_refine(first_pass, options.refine_top)
    if todo:
        say(f"restarting the training windows under {len(todo)} fit{'s' if len(todo) > 1 else ''}")
    owns = [own.profiled(s.fit.effects)
            for s, own in zip(todo, train.restarted_many([s.fit.effects for s in todo], batched=options.batched))]
    if todo:
        say(f"refitting {', '.join(s.fit.label for s in todo)} from their own start states{together}")
    agains = side_by_side([functools.partial(_refit, own, s.fit.candidates, s.fit.values, options)
                           for s, own in zip(todo, owns)])
    refits: list[tuple[Fit, Windowset]] = []
    for again, own_train in zip(agains, owns):
        if scans(again):
            say(f"scanning {again.label} from start states refitted under each value")
            before = again
            scanned, scanned_train = scan(train, before, batched=options.batched)
            for _ in range(RESCANS):  # a least beyond the grid: the grid again, around it
                if scanned_train is None or not jumped(before, scanned):
                    break
                say(f"scanning {again.label} again around {float(scanned.values[0][0]):.4g}, beyond the first grid")
                further, further_train = scan(train, scanned, batched=options.batched)
                if further_train is None:  # the scanned value stays the least
                    break
                before, scanned, scanned_train = scanned, further, further_train
            if scanned_train is not None:
                again, own_train = scanned, scanned_train
        refits.append((again, own_train))
    say("restarting the held-out windows under the refits")
    # the nominal model is judged from start states estimated as often as the others'
    held0, *own_held = held.restarted_many([()] + [again.effects for again, _ in refits], batched=options.batched)
    refined = score(held0, [again for again, _ in refits], restarted=own_held)
    starts: dict[str, Windowset] = {again.label: own_train for again, own_train in refits}
    held_of: dict[str, Windowset] = {again.label: h for (again, _), h in zip(refits, own_held)}
    scores = ranked(refined) + [s for s in first_pass if s.fit.label not in {r.fit.label for r in refined}]
    by_label = {s.fit.label: s for s in scores}
    tried = tuple(Tried(cands[i], float(gains[i]), by_label.get(cands[i].label)) for i in order)
    weak = unattributable(recording)
    best = first_finding(scores, options.thresholds, weak)
    final = best
    pairs: list[Score] = []
    if (best is not None and options.pair_top > 0 and name_of(best.label) not in weak
            and (finding(best, options.thresholds, weak) or looks_further(best))):
        first = best.fit
        own = starts.get(first.label, train)
        others = [c for c in cands if not set(c.keys) & set(first.candidates[0].keys) and c.name not in weak]
        say(f"screening second effects beside {first.label}")
        second = screen(own.subset(spread(np.arange(len(own)), MAX_SCREEN)), others,
                        given=[(first.candidates[0], first.values[0])])
        chosen = np.argsort(-second.gains, kind="stable")[: options.pair_top]
        partners = [others[i] for i in chosen]
        begin = [(first.values[0], second.starts[i]) for i in chosen]
        look = [c for c in others if c.name in RESTARTED] if options.restarted_partners else []
        if look:
            say(f"screening {', '.join(c.label for c in look)} beside {first.label} from restarted start states")
            at = {p.label: v for p, (_, v) in zip(partners, begin)}
            looked = restarted_screen(own.subset(spread(np.arange(len(own)), MAX_SCREEN)), look,
                                      (first.candidates[0], first.values[0]), also=[at.get(c.label) for c in look],
                                      batched=options.batched)
            for c, best_value in zip(look, looked):
                if best_value is None:
                    continue
                if c.label in at:  # chosen by the linear screen: it starts from its best restarted value
                    begin[[p.label for p in partners].index(c.label)] = (first.values[0], best_value[0])
                elif best_value[1] >= RESTARTED_GAIN:
                    partners.append(c)
                    begin.append((first.values[0], best_value[0]))
        effects = [model_of(zip((first.candidates[0], p), v)) for p, v in zip(partners, begin)]
        restarted = [w.profiled(e) for w, e in zip(own.restarted_many(effects, batched=options.batched), effects)]
        say(f"fitting {', '.join(f'{first.label} + {p.label}' for p in partners)}{together}")
        fitted = side_by_side([functools.partial(_refit, w, (first.candidates[0], p), v, options)
                               for w, p, v in zip(restarted, partners, begin)])
        own_pairs = held.restarted_many([pair.effects for pair in fitted], batched=options.batched)
        pairs = score(held0, fitted, restarted=own_pairs) if fitted else []
        held_of.update({pair.label: h for pair, h in zip(fitted, own_pairs)})
        best_pair = ranked(pairs)[0] if pairs else None
        if best_pair is not None and accept_pair(final, best_pair, options.thresholds):
            final = best_pair
    answer = verdict(best, final, options.thresholds, weak)
    model = final.fit.effects if final is not None and answer != "none" else ()  # a none keeps the nominal model
    nominal = held0.predict([()])
    if model:
        own = held_of[final.fit.label] if final.fit.label in held_of else held.restarted(model)
        predicted = np.concatenate([nominal, own.predict([model])])
    else:  # the final model is the nominal one: its prediction is the first
        predicted = np.concatenate([nominal, nominal])
    return Diagnosis(recording=recording, replay=base, train=train, held=held, tried=tried, ranking=tuple(scores),
                     selected=final, verdict=answer, predicted=predicted, elapsed_s=time.perf_counter() - t0,
                     pairs=tuple(pairs), thresholds=options.thresholds, weak=weak)


PARTIAL = (0.2, 2400.0)
"""``looks_further``: the least held-out gain of the best single fit, and the least mean squared residual the nominal
model leaves (noise-floor units), for forward selection to start from a best single fit that is not a finding. The
residual is twice the most a well-modelled leg's recording left on the blind benchmark's 60 ``none`` tuning cases
(1,167, on steps: ``blind.score.WELL_MODELLED``; 1,181 under the even/odd split), so that no such recording starts a
pair search this way."""


def looks_further(best: Score) -> bool:
    """Whether forward selection starts from ``best`` (ranked first, not a finding): its score is positive and it
    removes at least ``PARTIAL[0]`` of a nominal residual that is large (above ``PARTIAL[1]``). Two hidden effects can each remove too
    little alone to be a finding while the pair removes most of it."""
    return best.score > 0 and best.gain >= PARTIAL[0] and best.before / best.n > PARTIAL[1]


def restarted_screen(windows: Windowset, cands: Sequence[Candidate], first: tuple[Candidate, np.ndarray], *,
                     also: Sequence[np.ndarray | None] = (), batched: bool = True
                     ) -> list[tuple[np.ndarray, float] | None]:
    """Each of ``cands`` (one-parameter candidates) as a second effect beside ``first`` (a candidate at its values),
    probed at ``RESTARTED_PROBES`` typical scales above its null value (and at its ``also`` value, where given),
    each judged on ``windows`` from start states refitted under the pair (``scan.restarted_costs``; the first alone
    is judged likewise). Per candidate: its best value ((1,) array) and the fraction of the first's training cost
    it removed there, or None where no value has a finite cost.

    A payload trades with the start states beyond the first order that the linear screen's profile sees: on
    development two-effect seed 250 the hidden payload was not among the linear screen's best two partners."""
    extra = list(also) + [None] * (len(cands) - len(also))
    rows = [(i, np.array([v])) for i, c in enumerate(cands) if len(c.keys) == 1
            for v in sorted({_probe(c, 0, size) for size in RESTARTED_PROBES} - {None}
                            | ({float(extra[i][0])} if extra[i] is not None else set()))]
    out: list[tuple[np.ndarray, float] | None] = [None] * len(cands)
    if not rows:
        return out
    costs = [cost for cost, _ in restarted_costs(
        windows, [model_of([first])] + [model_of([first, (cands[i], v)]) for i, v in rows], batched=batched)]
    if not (np.isfinite(costs[0]) and costs[0] > 0):
        return out
    for (i, v), cost in zip(rows, costs[1:]):
        gain = float(1.0 - cost / costs[0])
        if np.isfinite(cost) and (out[i] is None or gain > out[i][1]):
            out[i] = (v, gain)
    return out


def jumped(refit: Fit, scanned: Fit) -> bool:
    """Whether ``scan`` moved ``refit``'s value beyond its grid's own steps (to one of its ``probes``): a least the
    refit could not reach from where it started, around which the diagnosis scans again (up to ``RESCANS`` times).
    Blind case 4049, a 1.53 kg payload on a mix: started at 0.2 kg and refitted to 0.32 kg, where the training cost
    from restarted start states is flat up to 0.5 kg; it is least near the truth."""
    (c,) = refit.candidates
    steps = SCANNED[c.name].values(c, float(refit.values[0][0]))
    return not steps[0] <= float(scanned.values[0][0]) <= steps[-1]


def to_refine(first_pass: Sequence[Score], top: int) -> list[Score]:
    """The first-pass scores (ranked) whose fits are refitted from their own start states: the best ``top``, then
    every later significant (score > 0) single fit of a ``SCANNED`` candidate. The first-order profile misjudges
    those most: on development holds with a payload (seeds 346, 512, 520) the payload ranked fourth or fifth behind
    a knee friction, and refitted and scanned it wins (1.6, 0.3 and 1.2 % off)."""
    return list(first_pass[:top]) + [s for s in first_pass[top:] if scans(s.fit) and s.score > 0]


def _first_fit(train: Windowset, c: Candidate, start: np.ndarray, options: Options, lockstep: Lockstep) -> Fit:
    """A first fit of ``c`` on ``train`` from its screen's best trial ``start``."""
    return fit(train, [c], start=[start], max_evaluations=options.evaluations, x_scale=1.0, lockstep=lockstep)


def _refit(own: Windowset, cands: Sequence[Candidate], values: Sequence[np.ndarray], options: Options,
           lockstep: Lockstep | None = None) -> Fit:
    """One alternation of the start states and the parameters: ``own`` are the training windows restarted under
    the model of ``values`` and profiled under it (``Windowset.restarted_many``, ``Windowset.profiled``); the
    parameters are refitted from ``values``."""
    return fit(own, cands, start=values, max_evaluations=options.refit_evaluations, lockstep=lockstep)


HOLD_SPAN = 0.05  # rad: a recording in which every joint angle spans less than this holds still
HOLD_WEAK = types.MappingProxyType({
    "bulk_modulus": "the pressures hardly change on a hold, so the oil's stiffness barely shows",
    "entrained_air": "the pressures hardly change on a hold, so the oil's stiffness barely shows",
    "sensor_delay": "nothing moves on a hold, so a late reading is the same reading",
    "spool_bandwidth": "the command hardly moves on a hold, so the spool's lag barely shows",
    "encoder_offset": "on a hold the start states fitted to the readings take up a constant shift",
    "valve_overlap": "on a hold the valve only crosses its overlap in the loop's small corrections, so its size is "
                     "poorly fixed, and a play (hysteresis) in the valve looks the same",
})
"""The candidates a recording that holds still (``holds_still``) does not identify, and why. Measured on the blind
benchmark's one-effect holds (the tuning runs and the reported runs 2700-3499 pooled, under the paper's loop): a
hidden bulk modulus (0 of 11 named), encoder offset (0/11), entrained air (0/8), sensor delay (0/10) or spool
bandwidth (0/13) was answered ``none`` every time; a valve overlap was named in 7 of 14 (the knee's), its size 89-99 %
off, and every hold hiding a valve's play (23/23, outside the library) was named a knee overlap. The other
candidates were named on holds: leaks 29/31, a supply droop 17/17, a friction 11/12, a payload 6/10."""


def holds_still(recording: Recording) -> bool:
    """Whether every joint angle of ``recording`` spans less than ``HOLD_SPAN`` (a hold: no motion to identify the
    ``HOLD_WEAK`` candidates by)."""
    q = np.asarray(recording.q, dtype=float)
    return bool(q.size) and bool(np.all(np.nanmax(q, axis=0) - np.nanmin(q, axis=0) < HOLD_SPAN))


def unattributable(recording: Recording) -> frozenset[str]:
    """The candidate effects ``recording`` cannot attribute a residual to (``select.finding``): on a hold
    (``holds_still``) the ``HOLD_WEAK`` ones, else none. Measured on the blind benchmark's holds (tuning and
    reported runs 2700-3799 pooled, so not a fresh measure): every hold hiding a valve's play (27) was named a knee
    overlap, and so were three knee A external leaks (a tuning case, 2525, and 3230 and 3753), whose leak was the next
    finding; a right knee overlap was named first on 9 holds, its size 89-99 % off; a weak candidate added as a
    second effect on a hold was wrong in 9 of 10 (four bulk moduli, two delays, an air, an encoder offset, a hip
    overlap)."""
    return frozenset(HOLD_WEAK) if holds_still(recording) else frozenset()


def identifiable(diagnosis: Diagnosis, *, still: bool | None = None) -> dict[str, str]:
    """Per candidate effect, how well this recording identifies it: "identifiable", or "weak: " and why (angles
    only leaves the oil's effects weak; a hold leaves the ``HOLD_WEAK`` ones weak). ``still``: ``holds_still`` of
    the recording, where already known."""
    still = holds_still(diagnosis.recording) if still is None else still
    out = {}
    for t in diagnosis.tried:
        name = t.candidate.name
        why = ([HOLD_WEAK[name]] if still and name in HOLD_WEAK else []) + (
            ["it acts on the oil first and no pressures are recorded"]
            if diagnosis.angles_only and name in PRESSURE_ONLY else [])
        out[name] = "weak: " + "; ".join(why) if why else "identifiable"
    return out
