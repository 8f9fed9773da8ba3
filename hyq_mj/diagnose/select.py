"""Scoring fitted candidates on held-out windows, ranking them, and the verdict.

Every judgement is in noise-floor units: ``S`` is the sum over the held-out windows' evaluated samples and every
observed channel of (residual / noise std)², taken window by window with each window's own error variance
(``fit.window_cost``; ``S = n (exp(L / n) - 1)`` with ``L = sum_w n_w log(1 + S_w / n_w)``): one window in which a
model errs wildly, at a joint limit say, does not decide the verdict alone. For a fit that lowers the nominal model's ``S0`` to ``S1`` with ``P``
parameters over ``n`` residual scalars:

- ``score = n log(S0 / S1) - P log(n)`` (the Bayesian information criterion's gain, in nats, with the residual
  variance unknown): significant when > 0;
- ``gain = (S0 - S1) / S0``, the fraction of the held-out residual removed: a finding must be large as well as
  significant, ``gain >= Thresholds.minimum_for`` its candidate (a level the blind benchmark's ``none``
  recordings, simulated at a finer step with other friction shapes, do not reach: higher for a candidate that also
  absorbs their model-form residual);
- the verdict: ``none`` when no candidate reaches it and the nominal residual is not far above the noise floor;
  ``found`` when the first finding of the ranking (or a pair, by forward selection) leaves less than
  ``Thresholds.leftover`` of the residual that was there (or the residual is back near the noise floor);
  ``unexplained`` otherwise: structure is there, the candidates remove only part of it;
- a candidate the recording cannot attribute (``weak``: on a hold, ``run.HOLD_WEAK``) is never a finding: where it
  is the only one significant, its structure is ``unexplained``, not named.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Collection, Sequence

import numpy as np

from hyq_mj.diagnose.fit import Fit, Windowset, equivalent, window_cost


@dataclasses.dataclass(frozen=True)
class Thresholds:
    """The verdict's thresholds, calibrated with ``python -m hyq_mj.blind.calibrate`` on the 270 tuning cases of the
    blind benchmark under the paper's lab loop (``benchmarks/blind/tuning-paper-*.json``: seeds 1100-1149 and
    2500-2699, and 700-719 ``none`` only; 60 ``none``, 21 outside, 189 with effects), diagnosed with the windows
    split by ``run.split`` (recalibrated 2026-12-25; the even/odd split's runs and thresholds are in
    ``benchmarks/blind/even-odd-split/``): every ``none`` case ``none``, top-1 76 % (143/189), both effects 44 %,
    outside ``unexplained`` 86 %, 9 % of the names wrong, with the hold rule (``finding``'s ``weak``). Under that
    loop the valve opens on the motions and a well-modelled leg's recordings leave at most 1,167 noise units to the
    nominal model (the P loop's, before: 2.4e4), so one table is left of the three:

    - ``stricter``: a candidate that removed much of a ``none`` case's residual (model-form: LuGre bristles
      resolved at the finer step, which the static friction law lacks) is held to just above its largest such gain
      (a bulk modulus removed up to 0.60 of a ``none`` case's residual, an encoder offset 0.30, a friction 0.29, a
      spool bandwidth 0.19; each is held to 0.02 above it; every other candidate at most 0.12, under ``minimum``);
    - ``partners`` (empty): a second effect that removed much of what a right first finding left, where it was not
      hidden, would need just above that;
    - ``tighter`` (empty: a right valve overlap once left 0.45): a finding of a candidate that left little when it
      was the hidden effect would have to leave at most a multiple of its largest such leftover. ``ceiling`` does
      that work now.

    Attributes:
      minimum: the least held-out gain (fraction of the nominal residual removed) that counts as a finding.
      stricter: ``(candidate name, minimum)`` pairs: a candidate that also absorbs the model-form residual of a
        well-modelled leg (a lower bulk modulus stands in for the dynamic friction's bristles of the ``none``
        walking cycles) needs this larger gain instead of ``minimum``.
      pair: the least further gain (fraction of what the first effect left) for a second effect.
      partners: ``(candidate name, minimum)`` pairs: a second effect of that name needs this larger further gain
        instead of ``pair`` (a bulk modulus or an encoder offset removes much of what any first effect leaves,
        true or not).
      leftover: a finding explains the residual when the fraction it leaves is at most this ...
      tighter: ``(candidate name, leftover)`` pairs: ... or at most this, for a finding of that candidate (one that,
        when it was the hidden effect, left little: a valve overlap that leaves much has fitted something else).
      floor: ... or when the mean squared residual left is at most this many times the noise floor's (1).
      ceiling: and never when the mean squared residual left is above this many times the noise floor's: however
        much of the residual a finding removed, that much structure is left unexplained (under the paper's loop and
        the even/odd split a right first finding left a median 553 noise units on the tuning cases, 90 % of them
        under 9,200, the most 6.5e5, and the valve overlap fitted alone to a valve's play 8.5e4 to 5.8e6 on the
        motions).
      structure: a nominal mean squared residual above this many times the floor is structure that a ``none``
        verdict would ignore: it is ``unexplained`` unless explained (twice the most a ``none`` tuning recording of
        the blind benchmark left, 1,167 on steps: ``blind.calibrate.structure_for``).
    """

    minimum: float = 0.2
    stricter: tuple[tuple[str, float], ...] = (("bulk_modulus", 0.62), ("encoder_offset", 0.32), ("friction", 0.31),
                                               ("spool_bandwidth", 0.21))
    pair: float = 0.6
    leftover: float = 0.6
    partners: tuple[tuple[str, float], ...] = ()
    tighter: tuple[tuple[str, float], ...] = ()
    floor: float = 4.0
    structure: float = 2400.0
    ceiling: float = 1e4

    def __post_init__(self) -> None:
        for name in ("minimum", "pair", "leftover"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"Thresholds.{name} is a fraction of a residual, in [0, 1]; got {value!r}")
        for name in ("floor", "structure", "ceiling"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"Thresholds.{name} is a multiple of the noise floor, > 0; got {getattr(self, name)!r}")
        for name in ("stricter", "partners", "tighter"):
            for entry in getattr(self, name):
                if not (isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[0], str)
                        and isinstance(entry[1], (int, float)) and 0.0 <= float(entry[1]) <= 1.0):
                    raise ValueError(f"Thresholds.{name} holds (candidate name, fraction in [0, 1]) pairs; "
                                     f"got {entry!r}")

    def minimum_for(self, label: str) -> float:
        """The least gain for the fit labelled ``label`` (``name[joint]``; a pair's by its first effect)."""
        return dict(self.stricter).get(name_of(label), self.minimum)

    def pair_for(self, partner: str) -> float:
        """The least further gain for a second effect labelled ``partner``: ``pair``, or that candidate's own
        ``partners`` entry or ``stricter`` minimum where that is larger."""
        name = partner.split("[")[0]
        return max(self.pair, dict(self.stricter).get(name, 0.0), dict(self.partners).get(name, 0.0))

    def leftover_for(self, label: str) -> float:
        """The most a finding labelled ``label`` may leave and explain the residual: ``leftover``, or a
        ``tighter`` candidate's own (a pair's: the loosest of its effects')."""
        own = dict(self.tighter)
        return max(min(self.leftover, own.get(part.split("[")[0], self.leftover)) for part in label.split(" + "))


@dataclasses.dataclass(frozen=True)
class Score:
    """A fit judged on the held-out windows.

    Attributes:
      fit: the fit.
      before, after: ``S0`` and ``S1`` (noise-floor units, windows weighted by their own variance).
      n: residual scalars.
      per_channel: (C, 2) the mean squared residual per channel before and after.
      per_window: (K, 2) the mean squared residual per held-out window before and after.
    """

    fit: Fit
    before: float
    after: float
    n: int
    per_channel: np.ndarray
    per_window: np.ndarray

    @property
    def label(self) -> str:
        return self.fit.label

    @property
    def parameters(self) -> int:
        return int(sum(v.size for v in self.fit.values))

    @property
    def gain(self) -> float:
        return (self.before - self.after) / self.before if self.before > 0 else 0.0

    @property
    def score(self) -> float:
        if self.after <= 0 or self.before <= 0:
            return 0.0
        return self.n * math.log(self.before / self.after) - self.parameters * math.log(self.n)


def score(held: Windowset, fits: Sequence[Fit], *, restarted: Sequence[Windowset] | None = None) -> list[Score]:
    """Every fit of ``fits`` judged on the held-out windows ``held`` (the nominal model and all fits one batch);
    with ``restarted``, fit i is judged from its own start states ``restarted[i]`` (the same windows)."""
    if restarted is None:
        r2 = held.judged([()] + [f.effects for f in fits]) ** 2  # (1 + F, K, n, C)
    else:
        predicted = np.concatenate([held.predict([()])] + [w.predict([f.effects]) for w, f in zip(restarted, fits)])
        r2 = held.residuals(predicted) ** 2
    valid = np.isfinite(held.observed)
    n = int(valid.sum())
    total = [equivalent(c, n) for c in window_cost(r2.sum(axis=(2, 3)), held.counts)]
    channel = r2.sum(axis=(1, 2)) / np.maximum(valid.sum(axis=(0, 1)), 1)
    window = r2.sum(axis=(2, 3)) / np.maximum(valid.sum(axis=(1, 2)), 1)
    return [Score(fit=f, before=float(total[0]), after=float(total[i + 1]), n=n,
                  per_channel=np.column_stack([channel[0], channel[i + 1]]),
                  per_window=np.column_stack([window[0], window[i + 1]])) for i, f in enumerate(fits)]


def ranked(scores: Sequence[Score]) -> list[Score]:
    """Best first: by score, ties by gain."""
    return sorted(scores, key=lambda s: (s.score, s.gain), reverse=True)


def significant(s: Score, thresholds: Thresholds) -> bool:
    """A finding: significant and large (``s.gain`` at least ``thresholds.minimum_for`` its candidate)."""
    return s.score > 0 and s.gain >= thresholds.minimum_for(s.label)


def beyond_structure(s: Score, thresholds: Thresholds) -> bool:
    """Whether the nominal model's mean squared residual per scalar (noise-floor units) on ``s``'s windows is above
    ``thresholds.structure``: more than a well-modelled leg's recording leaves, so not a ``none``."""
    return s.before / s.n > thresholds.structure


def name_of(label: str) -> str:
    """The effect name of a fit's label (``name[joint]``; a pair's by its first effect)."""
    return label.split(" + ")[0].split("[")[0]


def finding(s: Score, thresholds: Thresholds, weak: Collection[str] = ()) -> bool:
    """``significant``, and its (first) effect not among ``weak``: the candidates the recording cannot attribute
    (on a hold ``run.HOLD_WEAK``: a valve's play leaves what an overlap leaves, and its size is not fixed)."""
    return significant(s, thresholds) and name_of(s.label) not in weak


def first_finding(scores: Sequence[Score], thresholds: Thresholds, weak: Collection[str] = ()) -> Score | None:
    """The first of ``scores`` (ranked) that is a ``finding``, else the first significant one (a candidate of
    ``weak``: its structure is ``unexplained``), else the first, else None: a candidate held to a stricter minimum,
    or one the recording cannot attribute, does not hide a finding ranked below it."""
    return next((s for s in scores if finding(s, thresholds, weak)),
                next((s for s in scores if significant(s, thresholds)), scores[0] if scores else None))


RIVAL = 2.0
"""A single fit that is a finding too and leaves at most this many times the held-out residual that the named first
effect leaves alone is its rival (``rivals``). Chosen before the fresh run 3600-3699: on the tuning cases' right
first findings, 18 of 145 had a rival at 2 (10 at 1.5, 30 at 3)."""


def alone(scores: Sequence[Score], final: Score) -> Score | None:
    """The single fit of ``final``'s first effect among ``scores``, or None."""
    return next((s for s in scores if s.label == final.label.split(" + ")[0]), None)


def rivals(scores: Sequence[Score], final: Score, thresholds: Thresholds, *, factor: float = RIVAL,
           weak: Collection[str] = ()) -> list[Score]:
    """The single fits of ``scores`` (ranked) other than the effects of ``final`` that are findings themselves
    (``finding``, with the candidates the recording cannot attribute, ``weak``, left out) and leave at most
    ``factor`` times the held-out residual that ``final``'s first effect leaves alone: explanations the recording
    tells from the named one only weakly (on a hold a payload and a knee friction both take up the load the loop
    holds). Empty where the first effect has no single score among ``scores``."""
    named = final.label.split(" + ")
    first = alone(scores, final)
    if first is None:
        return []
    return [s for s in scores if " + " not in s.label and s.label not in named and finding(s, thresholds, weak)
            and s.after <= factor * first.after]


def explains(s: Score, thresholds: Thresholds) -> bool:
    """The fit leaves little of the nominal residual (at most ``thresholds.leftover_for`` it), or a residual near
    the noise floor; and in either case no more than ``thresholds.ceiling`` times the floor."""
    if s.after / s.n > thresholds.ceiling:
        return False
    return (s.after / s.before <= thresholds.leftover_for(s.label)) or (s.after / s.n <= thresholds.floor)


def accept_pair(single: Score, pair: Score, thresholds: Thresholds) -> bool:
    """Forward selection's rule: the pair raises the score and removes at least ``thresholds.pair`` of what the
    single effect left (a partner held to a stricter minimum, that much of it: a bulk modulus removes much of any
    model-form residual that a first effect leaves)."""
    further = (single.after - pair.after) / single.after if single.after > 0 else 0.0
    return pair.score > single.score and further >= thresholds.pair_for(pair.label.split(" + ")[-1])


def verdict(best: Score | None, final: Score | None, thresholds: Thresholds, weak: Collection[str] = ()) -> str:
    """``found``, ``none`` or ``unexplained`` from the best single fit and the final selection (see the module); a
    final selection whose first effect is among ``weak`` (candidates the recording cannot attribute) is not
    ``found``: where it is significant, the structure it removes is ``unexplained``."""
    if best is None:
        return "none"
    if final is not None and finding(final, thresholds, weak) and explains(final, thresholds):
        return "found"
    if significant(best, thresholds) or beyond_structure(best, thresholds):
        return "unexplained"
    return "none"
