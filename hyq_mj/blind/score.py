"""Judging a diagnosis against the hidden truth of a blind case."""

from __future__ import annotations

import dataclasses
import types

import numpy as np

from hyq_mj.blind.cases import Case
from hyq_mj.diagnose.run import Diagnosis, holds_still
from hyq_mj.diagnose.select import Score, rivals


DETECTABLE = 1.0
"""A detectability (``synth.detectability``, noise units) below this moves the signals less than the sensors' own
noise: such a case is reported apart (no method can be asked to find it)."""

IDENTIFIED = 0.05
"""A fitted magnitude whose own relative std is at most this is identified by the recording (its 3-std band is
within 15 %)."""


WELL_MODELLED = types.MappingProxyType({"hold": 2.97, "walk": 187.0, "chirp": 194.0, "mix": 202.0, "steps": 1167.0})
"""Per excitation, the most mean squared held-out residual (noise-floor units) that the nominal model left on a
well-modelled leg's recording under the paper's loop: the 60 ``none`` tuning cases (seeds 700-719, 1100-1149 and
2500-2699; ``benchmarks/blind/tuning-paper-*.json``). A recording that leaves no more than this does not show its
hidden physics above the model-form residual every recording carries: no threshold on the residual's size can tell
it from a ``none`` case."""


@dataclasses.dataclass(frozen=True)
class Outcome:
    """One case's result.

    Attributes:
      seed, kind: the case.
      truth: the hidden labels (``valve_hysteresis`` outside the library, empty for ``none``).
      verdict: the diagnosis' verdict.
      found: the labels it named (empty unless ``found``).
      ranking: the fitted candidates' labels, best first.
      top1, top3: the (first) true effect named first / within the first three of the ranking (None for ``none``
        and outside cases).
      both: for two-effect cases, both named.
      errors: relative errors of the fitted magnitudes where the truth has the candidate's law, by label.
      nrmse_before, nrmse_after: mean held-out NRMSE over the channels.
      elapsed_s: diagnosis wall time.
      scores: every judged model (single fits and pairs) by label: held-out ``score``, ``gain``, ``left`` (the
        fraction of the nominal residual it leaves), ``floor`` (its mean squared residual in noise-floor units),
        ``before`` (the nominal model's, judged as it was) and, for single candidates, ``screen``: what the
        thresholds are calibrated from; since 2026-12-25 also ``channels`` ((C, 2) per channel) and ``windows``
        ((K, 2) per held-out window): the mean squared residual before and after, noise-floor units; and
        ``values``, ``stds``: the fitted parameters, SI units (``_detail``).
      detectability: ``synth.detectability`` of the case (mean squared change of the signals, noise units).
      excitation: the lab excitation of the recording.
      spreads: the fit's own relative std (``Fit.std``: per parameter the larger of the Gauss-Newton and the sandwich
        std) of each magnitude in ``errors``, by label.
      alone: for two-effect cases, each truth's own detectability (the case with only that effect hidden), by
        label: a second effect can be too small to be seen at all.
      controller: the lab loop the recording was made under (``synth.CONTROLLERS``; results stored before this
        field were all made under ``p``).
      rivals: for a finding, the single fits that explain nearly as much as its first effect
        (``diagnose.select.rivals``); None where the run did not record them (before 2026-12-24).
      holds_still: whether the diagnosis took the recording for a hold (``diagnose.run.holds_still``: on a hold it
        names none of ``run.HOLD_WEAK``); None where the run did not record it (runs made before the
        field).
    """

    seed: int
    kind: str
    truth: tuple[str, ...]
    verdict: str
    found: tuple[str, ...]
    ranking: tuple[str, ...]
    top1: bool | None
    top3: bool | None
    both: bool | None
    errors: dict[str, float]
    nrmse_before: float
    nrmse_after: float
    elapsed_s: float
    scores: dict[str, dict[str, float]] = dataclasses.field(default_factory=dict)
    detectability: float = float("nan")
    excitation: str = ""
    spreads: dict[str, float] = dataclasses.field(default_factory=dict)
    alone: dict[str, float] = dataclasses.field(default_factory=dict)
    controller: str = "p"
    rivals: tuple[str, ...] | None = None
    holds_still: bool | None = None

    @property
    def seen(self) -> bool:
        """Whether the hidden physics moves the signals by at least the sensors' noise (``DETECTABLE``): for a
        two-effect case, each effect alone (unknown, and so False, where a run did not measure that)."""
        if not np.isfinite(self.detectability) or self.detectability < DETECTABLE:
            return False
        if len(self.truth) > 1 and len(self.alone) < len(self.truth):
            return False
        return all(v >= DETECTABLE for v in self.alone.values())

    @property
    def residual(self) -> float:
        """The nominal model's mean squared held-out residual, noise-floor units (the smaller of its two judgements:
        from the nominal start states and from restarted ones), from ``scores``; NaN where nothing was judged."""
        values = [s["before"] for s in self.scores.values() if isinstance(s, dict) and "before" in s]
        return float(min(values)) if values else float("nan")

    @property
    def visible(self) -> bool | None:
        """Whether the recording leaves the nominal model more than a well-modelled leg's recording of the same
        excitation does (``WELL_MODELLED``); None where that level is not known (another loop, a mixed name)."""
        level = WELL_MODELLED.get(self.excitation) if self.controller == "paper" else None
        residual = self.residual
        if level is None or not np.isfinite(residual):
            return None
        return residual > level

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def judge(case: Case, d: Diagnosis, *, detectability: float = float("nan"),
          alone: dict[str, float] | None = None) -> Outcome:
    """The outcome of diagnosis ``d`` of ``case`` (``detectability``: ``synth.detectability`` of it; ``alone``:
    that of each of its truths alone, by label)."""
    labels = tuple(t.label for t in case.truths)
    found = tuple(c.label for c in d.selected.fit.candidates) if d.verdict == "found" and d.selected else ()
    ranking = tuple(s.fit.label for s in d.ranking)
    top1 = top3 = both = None
    if case.kind in ("one", "two"):
        top1 = bool(found) and found[0] in labels
        named = list(found) + [r for r in ranking if r not in found]
        top3 = any(label in named[:3] for label in labels)
        if case.kind == "two":
            both = all(label in found for label in labels)
    errors, spreads = {}, {}
    if d.selected is not None and found:
        for t in case.truths:
            if not t.same_law or t.label not in found:
                continue
            i = found.index(t.label)
            value = float(d.selected.fit.values[i][0])
            errors[t.label] = abs(value - t.value) / abs(t.value)
            spreads[t.label] = float(d.selected.fit.std[i][0]) / abs(t.value)
    before, after = d.nrmse(0), d.nrmse(1)
    scores: dict[str, dict[str, float]] = {}
    for s in list(d.ranking) + list(d.pairs):
        scores[s.fit.label] = dict(score=s.score, gain=s.gain, left=s.after / s.before if s.before > 0 else 1.0,
                                   floor=s.after / s.n, before=s.before / s.n, **_detail(s))
    for t in d.tried:
        scores.setdefault(t.candidate.label, {})["screen"] = t.screen
    close = tuple(r.label for r in rivals(d.ranking, d.selected, d.thresholds, weak=d.weak)) if found else ()
    return Outcome(seed=case.seed, kind=case.kind, truth=labels, verdict=d.verdict, found=found, ranking=ranking,
                   top1=top1, top3=top3, both=both, errors=errors,
                   nrmse_before=float(np.mean(list(before.values()))), nrmse_after=float(np.mean(list(after.values()))),
                   elapsed_s=d.elapsed_s, scores=scores, detectability=detectability,
                   excitation=case.synthesis.excitation, spreads=spreads,
                   alone=dict(alone or {}), controller=case.synthesis.controller, rivals=close,
                   holds_still=holds_still(d.recording))


def _detail(s: Score) -> dict[str, list[float]]:
    """What a stored score keeps beyond the verdict's figures, for checks made after the run: the mean squared
    residual per channel and per held-out window (noise-floor units) before and after, and the fitted values and
    stds, SI units, in the order of the fit's candidates and their keys."""
    return dict(channels=s.per_channel.tolist(), windows=s.per_window.tolist(),
                values=[float(x) for v in s.fit.values for x in np.ravel(v)],
                stds=[float(x) for v in s.fit.std for x in np.ravel(v)])


def failed(case: Case, error: Exception, elapsed_s: float, *, detectability: float = float("nan"),
           alone: dict[str, float] | None = None) -> Outcome:
    """The outcome of a case whose diagnosis raised: verdict ``error`` (a miss), the message kept."""
    one = case.kind in ("one", "two")
    return Outcome(seed=case.seed, kind=case.kind, truth=tuple(t.label for t in case.truths), verdict="error",
                   found=(), ranking=(), top1=False if one else None, top3=False if one else None,
                   both=False if case.kind == "two" else None, errors={}, nrmse_before=float("nan"),
                   nrmse_after=float("nan"), elapsed_s=elapsed_s, excitation=case.synthesis.excitation,
                   scores={"error": {"message": f"{type(error).__name__}: {error}"}}, detectability=detectability,
                   alone=dict(alone or {}), controller=case.synthesis.controller)


def load(path) -> list[Outcome]:
    """The outcomes a blind run's ``results.json`` at ``path`` holds (as ``Outcome.as_dict`` wrote them)."""
    import json
    import pathlib

    rows = json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    names = {f.name for f in dataclasses.fields(Outcome)}
    try:
        return [Outcome(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in row.items() if k in names})
                for row in rows]
    except (TypeError, AttributeError) as error:
        raise ValueError(f"{path}: not a blind run's results.json ({error})") from None


def table(outcomes: list[Outcome]) -> str:
    """The benchmark's summary: confusion matrix, accuracies, false findings, parameter errors, NRMSE, times."""
    lines = []
    truths = sorted({(o.truth[0].split("[")[0] if o.truth else "none") for o in outcomes})
    answers = sorted({(o.found[0].split("[")[0] if o.found else o.verdict) for o in outcomes})
    width = max([len(t) for t in truths + answers] + [8])
    lines.append("confusion matrix (rows: the first hidden effect; columns: the first effect named, or the verdict)")
    lines.append(" " * (width + 2) + " ".join(a[:width].rjust(width) for a in answers))
    for t in truths:
        row = [sum(1 for o in outcomes if (o.truth[0].split("[")[0] if o.truth else "none") == t and
                   (o.found[0].split("[")[0] if o.found else o.verdict) == a) for a in answers]
        lines.append(t.ljust(width + 2) + " ".join(str(v).rjust(width) for v in row))

    def rate(values: list[bool]) -> str:
        return f"{100 * np.mean(values):.0f} % ({sum(values)}/{len(values)})" if values else "n/a (0 cases)"

    lines.append(f"top-1 correct (effect and place), one- and two-effect cases: "
                 f"{rate([o.top1 for o in outcomes if o.top1 is not None])}")
    lines.append(f"true effect in the top 3: {rate([o.top3 for o in outcomes if o.top3 is not None])}")
    seen = [o for o in outcomes if o.top1 is not None and np.isfinite(o.detectability)]
    if seen:
        for low, high in ((0.0, 1.0), (1.0, 1e4), (1e4, 1e6), (1e6, np.inf)):
            mine = [o for o in seen if low <= o.detectability < high]
            lines.append(f"  detectability {low:g} to {high:g} (mean squared change of the signals, noise units): "
                         f"top-1 {rate([o.top1 for o in mine])}, top-3 {rate([o.top3 for o in mine])}")
    lines.append(f"  where the hidden physics is detectable (>= {DETECTABLE:g}; two effects: each alone): top-1 "
                 f"{rate([o.top1 for o in outcomes if o.top1 is not None and o.seen])}, top-3 "
                 f"{rate([o.top3 for o in outcomes if o.top3 is not None and o.seen])}")
    shown = [o for o in outcomes if o.top1 is not None and o.visible is not None]
    if shown:
        lines.append("  where the nominal model's held-out residual is above what a well-modelled leg's recording of "
                     "the excitation leaves (blind.score.WELL_MODELLED): top-1 "
                     f"{rate([o.top1 for o in shown if o.visible])}; where it is not: top-1 "
                     f"{rate([o.top1 for o in shown if not o.visible])}")
    by = sorted({o.excitation for o in outcomes if o.top1 is not None and o.excitation})
    if by:
        lines.append("  top-1 by excitation: " + ", ".join(
            f"{e} {rate([o.top1 for o in outcomes if o.top1 is not None and o.excitation == e])}" for e in by))
    lines.append(f"both effects found, two-effect cases: {rate([o.both for o in outcomes if o.both is not None])}; "
                 f"where each alone is detectable: {rate([o.both for o in outcomes if o.both is not None and o.seen])}")
    lines.append(f"none cases answered none: {rate([o.verdict == 'none' for o in outcomes if o.kind == 'none'])}; "
                 f"false findings on none cases: {rate([o.verdict == 'found' for o in outcomes if o.kind == 'none'])}")
    lines.append(f"one-effect findings with a spurious second effect: "
                 f"{rate([len(o.found) > 1 for o in outcomes if o.kind == 'one' and o.found])}; wrong effects named in all "
                 f"findings: {rate([f not in o.truth for o in outcomes if o.found for f in o.found])}")
    told = [o for o in outcomes if o.found and o.rivals is not None]
    if told:
        right = [o for o in told if o.top1]
        lines.append(f"findings with rivals (diagnose.select.rivals): right first findings with one "
                     f"{rate([bool(o.rivals) for o in right])}; other findings whose hidden effect was a rival "
                     f"{rate([any(r in o.truth for r in o.rivals) for o in told if not o.top1])}")
    lines.append(f"outside-library cases answered unexplained: "
                 f"{rate([o.verdict == 'unexplained' for o in outcomes if o.kind == 'outside'])}; where detectable: "
                 f"{rate([o.verdict == 'unexplained' for o in outcomes if o.kind == 'outside' and o.seen])}")
    errs = [e for o in outcomes for e in o.errors.values()]
    if errs:
        lines.append(f"fitted magnitude error where the law is the candidate's: median {100 * np.median(errs):.1f} %, "
                     f"within 15 %: {rate([e <= 0.15 for e in errs])}")
        pairs = [(o.errors[k], o.spreads[k]) for o in outcomes for k in o.errors if k in o.spreads]
        if pairs:
            tight = [e for e, s in pairs if np.isfinite(s) and s <= IDENTIFIED]
            lines.append(f"  within 2 of the fit's own std: {rate([e <= 2 * s for e, s in pairs if np.isfinite(s)])}; "
                         f"identified (own std <= {100 * IDENTIFIED:g} %): within 15 % {rate([e <= 0.15 for e in tight])}")
    else:
        lines.append("fitted magnitude error: no case with the candidate's own law was found")
    for kind in ("one", "two", "none", "outside"):
        mine = [o for o in outcomes if o.kind == kind and np.isfinite(o.nrmse_before)]
        if mine:
            lines.append(f"held-out NRMSE ({kind}, mean over channels): before {np.nanmean([o.nrmse_before for o in mine]):.4f}"
                         f", after {np.nanmean([o.nrmse_after for o in mine]):.4f}")
    level = [o.nrmse_after for o in outcomes if o.kind == "none" and np.isfinite(o.nrmse_after)]
    effect = [o for o in outcomes if o.kind in ("one", "two") and np.isfinite(o.nrmse_before)]
    if level and effect:
        floor = 1.2 * float(np.mean(level))
        lines.append(f"held-out NRMSE down by >= 50 % or to <= 1.2x the none cases' ({floor:.4f}), case by case: "
                     f"{rate([o.nrmse_after <= 0.5 * o.nrmse_before or o.nrmse_after <= floor for o in effect])}")
    times = [o.elapsed_s for o in outcomes]
    lines.append(f"time per recording: median {np.median(times):.1f} s, max {np.max(times):.1f} s")
    lines.append(f"recordings made under the lab loop(s): {', '.join(sorted({o.controller for o in outcomes}))}")
    return "\n".join(lines)
