"""Calibrating the verdict's thresholds on the blind benchmark's tuning cases.

``python -m hyq_mj.blind.calibrate RESULTS.json [...] [--none-rate R]`` reads the ``results.json`` of blind runs on
tuning seeds (below ``REPORTED``, 2700) under one lab loop, re-derives every case's verdict from the held-out scores
it stored (each candidate's and each pair's ``score``, ``left``, ``floor``, ``before``) under each set of thresholds
of a grid, and prints the set that names the most hidden effects first, with a quarter weight each for finding both
effects of two-effect cases, answering ``unexplained`` for outside-library effects and not naming wrong effects,
while answering ``none`` on at least ``R`` of the ``none`` cases (ties go to the stricter set). The rule is
``select.first_finding`` and ``select.accept_pair`` themselves, run on the stored numbers, and ``select.verdict``
on arrays over the cases (``walk``; the set chosen is checked against ``rates``, which runs ``select.verdict`` case
by case: the full grid takes seconds, not minutes). Pairs
were judged in the run only for its own first finding, so a grid point whose first finding differs from the run's
has no pair to consider.

Each candidate's own minimum comes from the ``none`` cases: a candidate that removes much of a well-modelled leg's
model-form residual (on the walking cycles a softer oil imitates the LuGre bristles the static friction law lacks)
is held to just above the largest gain it reached on them, plus a margin the grid chooses (``stricter_for``).
Likewise from the one-effect cases: a second effect of a candidate that removed much of what a right first finding
left (where it was not hidden) needs more than that (``partners_for``), and a finding of a candidate that left little
when it was the hidden effect must leave little to explain the residual (``tighter_for``): a valve overlap that
leaves half the residual has fitted something the library lacks.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import pathlib
import sys
from typing import Iterable, Iterator, Sequence

import numpy as np

from hyq_mj.diagnose.run import HOLD_WEAK
from hyq_mj.diagnose.select import Thresholds, accept_pair, finding, first_finding, name_of, significant, verdict

REPORTED = 2700
"""Seeds from here on are the reported ones. Under the P loop, seeds 1000-1099 and each hundred from 2000 to 2399
were reported once, then tuned on, and 2400-2499 reported once; under the paper's loop, 1100-1149, 2500-2599 and
700-719 (``none`` only) were the tuning set, 2600-2699 were reported once and then joined it, and each hundred from
2700 to 3299 was reported once, then 3300-3399, 3400-3499, 3500-3599, 3600-3699, 3700-3799, 3800-3899, 3900-3999,
4000-4099, 4100-4159, 4160-4176 (16 cases: a run stopped to rerun the tuning cases under a new split; 4175's
answer was never seen), 4177-4226 (50 cases, the first under the new split), 4227-4326, 4327-4376 (50 cases,
then again at 20 s), 4377-4476 and 4477-4576; a next report starts at 4577."""
GRID = {
    "minimum": (0.2, 0.3, 0.4, 0.5, 0.6),
    "margin": (0.0, 0.02, 0.05),
    "pair": (0.3, 0.4, 0.5, 0.6),
    "leftover": (0.4, 0.5, 0.6),
    "ceiling": (1e4, 3e4, 1e5, 3e5, 1e6, math.inf),
    "partner_margin": (None, 0.0, 0.05, 0.1),
    "leftover_factor": (None, 2.0, 3.0),
}
"""The thresholds tried (``floor`` is held at its default, and ``structure`` is ``structure_for`` the cases unless a
grid names it; ``ceiling`` is the most a finding may leave, in noise-floor units). ``margin`` sets the ``stricter``
minima (``stricter_for``), ``partner_margin`` the ``partners`` minima (``partners_for``) and ``leftover_factor`` the
``tighter`` leftovers (``tighter_for``; a factor, not a margin: a candidate's few right findings leave fractions
from 0.004 to 0.4, and the largest of a handful underestimates the next one's: under the paper's loop a right valve
overlap left at most 0.004, its outside-library play 0.2-0.4); None leaves those out."""
MARGINS = ("margin", "partner_margin", "leftover_factor")
STRUCTURE_FACTOR = 2.0
"""``structure_for``: a ``none`` verdict's largest nominal residual, as a multiple of the most a well-modelled leg's
recording left in the tuning set. ``structure`` is not chosen for its rates: a grid level between that most and the
least an effect case leaves changes no rate, and a tie-break would then pick its end of the grid; twice the most a
``none`` case left answers ``unexplained`` where a ``none`` would claim the model agrees with a recording it misses
by more than any well-modelled leg did."""


def absorbed(cases: Sequence[dict]) -> dict[str, float]:
    """Per candidate effect, the largest held-out gain of a significant fit of it (score > 0) on the ``none`` cases:
    how much of a well-modelled leg's model-form residual that candidate absorbs."""
    out: dict[str, float] = {}
    for c in cases:
        if c["kind"] != "none":
            continue
        for label, s in c["scores"].items():
            if " + " in label or "score" not in s or s["score"] <= 0 or s["before"] <= 0:
                continue
            name = label.split("[")[0]
            out[name] = max(out.get(name, 0.0), (s["before"] - s["floor"]) / s["before"])
    return out


def structure_for(cases: Sequence[dict], factor: float = STRUCTURE_FACTOR) -> float | None:
    """``Thresholds.structure``: ``factor`` times the largest nominal mean squared residual per scalar (noise-floor
    units) that a ``none`` case's recording left (its fits' largest ``before``), rounded up to two significant
    figures; None where there is no ``none`` case with a score."""
    most = max((s["before"] for c in cases if c["kind"] == "none" for label, s in c["scores"].items()
                if " + " not in label and isinstance(s, dict) and s.get("before", 0.0) > 0.0), default=None)
    if most is None:
        return None
    value = factor * most
    step = 10.0 ** (math.floor(math.log10(value)) - 1)
    return float(math.ceil(value / step - 1e-9) * step)


def _level(value: float) -> float:
    """``value`` rounded up to the next 0.01 above it, at most 1."""
    return round(min(math.floor(value * 100.0 + 1e-9) / 100.0 + 0.01, 1.0), 2)


def stricter_for(gains: dict[str, float], minimum: float, margin: float) -> tuple[tuple[str, float], ...]:
    """``Thresholds.stricter``: every candidate whose ``absorbed`` gain plus ``margin`` reaches ``minimum`` is held
    to just above that (the next 0.01), in name order."""
    return tuple((n, _level(g + margin)) for n, g in sorted(gains.items()) if _level(g + margin) > minimum)


def _right_first(c: dict) -> str | None:
    """The label of a one-effect case's hidden effect where the run ranked it first, else None."""
    return c["ranking"][0] if c["kind"] == "one" and c["ranking"] and c["ranking"][0] in c["truth"] else None


def spurious(cases: Sequence[dict]) -> dict[str, float]:
    """Per candidate effect, the largest further gain (fraction of what the first finding left) of a pair in which
    it was the second effect of a one-effect case whose hidden effect was found first: how much of what a right
    finding leaves that candidate absorbs."""
    out: dict[str, float] = {}
    for c in cases:
        first = _right_first(c)
        if first is None or "floor" not in c["scores"].get(first, {}):
            continue
        left = c["scores"][first]["floor"]
        for label, s in c["scores"].items():
            if not label.startswith(first + " + ") or "floor" not in s or left <= 0:
                continue
            name = label.split(" + ")[1].split("[")[0]
            out[name] = max(out.get(name, 0.0), (left - s["floor"]) / left)
    return out


def explained(cases: Sequence[dict]) -> dict[str, float]:
    """Per candidate effect, the largest fraction of the nominal residual its fit left on a one-effect case whose
    hidden effect it was and was ranked first."""
    out: dict[str, float] = {}
    for c in cases:
        first = _right_first(c)
        s = c["scores"].get(first, {}) if first is not None else {}
        if "floor" not in s or s["before"] <= 0:
            continue
        name = first.split("[")[0]
        out[name] = max(out.get(name, 0.0), s["floor"] / s["before"])
    return out


def partners_for(gains: dict[str, float], pair: float, margin: float) -> tuple[tuple[str, float], ...]:
    """``Thresholds.partners``: every candidate whose ``spurious`` further gain plus ``margin`` reaches ``pair``,
    held to just above that, in name order."""
    return tuple((n, _level(g + margin)) for n, g in sorted(gains.items()) if _level(g + margin) > pair)


def tighter_for(lefts: dict[str, float], leftover: float, factor: float) -> tuple[tuple[str, float], ...]:
    """``Thresholds.tighter``: every candidate whose ``explained`` leftover times ``factor`` stays below
    ``leftover``, allowed just above that, in name order."""
    return tuple((n, _level(v * factor)) for n, v in sorted(lefts.items()) if _level(v * factor) < leftover)


@dataclasses.dataclass(frozen=True)
class Stored:
    """A held-out score as ``results.json`` keeps it, per scalar (``n`` = 1): what ``select`` reads of a Score, so
    that ``select``'s rules (``accept_pair``, ``explains``, ``verdict``) run on stored numbers."""

    label: str
    score: float
    before: float
    after: float
    n: int = 1

    @classmethod
    def of(cls, label: str, stored: dict) -> "Stored":
        """From one entry of a stored case's ``scores`` (``score.Outcome.scores``: its ``floor`` is the after)."""
        return cls(label, stored["score"], stored["before"], stored["floor"])

    @property
    def gain(self) -> float:
        return (self.before - self.after) / self.before if self.before > 0 else 0.0


@dataclasses.dataclass(frozen=True)
class Rates:
    """What a set of thresholds gives on the cases: fractions (and counts) of each target."""

    top1: tuple[int, int]
    both: tuple[int, int]
    none: tuple[int, int]
    outside: tuple[int, int]
    spurious: tuple[int, int] = (0, 0)

    @staticmethod
    def _f(pair: tuple[int, int]) -> float:
        return pair[0] / pair[1] if pair[1] else 1.0

    def line(self) -> str:
        def one(name: str, pair: tuple[int, int]) -> str:
            return f"{name} {100 * self._f(pair):.0f} % ({pair[0]}/{pair[1]})"

        return ", ".join([one("top-1", self.top1), one("both", self.both), one("none->none", self.none),
                          one("outside->unexplained", self.outside), one("wrong names", self.spurious)])


def _scores(case: dict) -> tuple[list[Stored], list[Stored]]:
    singles, pairs = [], []
    for label, s in case["scores"].items():
        if "score" not in s:
            continue
        (pairs if " + " in label else singles).append(Stored.of(label, s))
    order = {label: i for i, label in enumerate(case["ranking"])}
    singles.sort(key=lambda x: order.get(x.label, len(order)))
    pairs.sort(key=lambda x: (x.score, x.gain), reverse=True)
    return singles, pairs


def weak(case: dict) -> frozenset[str]:
    """The candidates a stored case's diagnosis could not attribute (``diagnose.run.unattributable``): on a hold,
    ``run.HOLD_WEAK``. Results stored before ``holds_still`` was recorded are taken for holds by their excitation
    (``hold``; a leak that lets a hold sag past ``run.HOLD_SPAN`` makes the two differ)."""
    still = case.get("holds_still")
    still = case.get("excitation") == "hold" if still is None else still
    return frozenset(HOLD_WEAK) if still else frozenset()


def _select(singles: list[Stored], pairs: list[Stored], thresholds: Thresholds, cannot: frozenset[str] = frozenset()
            ) -> tuple[Stored | None, Stored | None]:
    """A stored case's first finding (``select.first_finding``) and its final selection: its own best pair where
    ``select.accept_pair`` takes it, else the finding itself (as ``diagnose.run.diagnose``: no pair from a first
    effect of ``cannot``, the candidates the case's recording cannot attribute, no partner of ``cannot``)."""
    best = first_finding(singles, thresholds, cannot)
    own = [q for q in pairs if best is not None and q.label.startswith(best.label + " + ")
           and name_of(best.label) not in cannot and q.label.split(" + ")[-1].split("[")[0] not in cannot]
    return best, (own[0] if own and accept_pair(best, own[0], thresholds) else best)


def rederive(case: dict, thresholds: Thresholds, *, parsed: tuple[list[Stored], list[Stored]] | None = None
             ) -> tuple[str, tuple[str, ...]]:
    """The verdict and the named labels of one stored case under ``thresholds`` (``parsed``: its ``_scores``,
    where already read)."""
    cannot = weak(case)
    best, final = _select(*(_scores(case) if parsed is None else parsed), thresholds, cannot)
    answer = verdict(best, final, thresholds, cannot)
    return answer, (tuple(final.label.split(" + ")) if answer == "found" and final is not None else ())


def rates(cases: Sequence[dict], thresholds: Thresholds, *,
          parsed: Sequence[tuple[list[Stored], list[Stored]]] | None = None) -> Rates:
    """What ``thresholds`` give on the stored ``cases`` (``parsed``: their ``_scores``, read once for a grid)."""
    parsed = [_scores(c) for c in cases] if parsed is None else parsed
    top1 = [0, 0]
    both = [0, 0]
    none = [0, 0]
    outside = [0, 0]
    spurious = [0, 0]
    for c, stored in zip(cases, parsed):
        answer, found = rederive(c, thresholds, parsed=stored)
        if c["kind"] in ("one", "two"):
            spurious[0] += sum(f not in c["truth"] for f in found)
            spurious[1] += len(found)
            top1[1] += 1
            top1[0] += bool(found) and found[0] in c["truth"]
            if c["kind"] == "two":
                both[1] += 1
                both[0] += all(t in found for t in c["truth"])
        else:  # every name given to a none or an outside-library case is wrong
            spurious[0] += len(found)
            spurious[1] += len(found)
            tally = none if c["kind"] == "none" else outside
            tally[1] += 1
            tally[0] += answer == ("none" if c["kind"] == "none" else "unexplained")
    return Rates(tuple(top1), tuple(both), tuple(none), tuple(outside), tuple(spurious))


def _key(t: Thresholds, r: Rates, none_rate: float, margins: tuple) -> tuple:
    """What ``calibrate`` maximises: admissible first, then the weighted rates, then the stricter set."""
    margin, partner, tight = margins
    admissible = Rates._f(r.none) >= none_rate
    wrong = r.spurious[0] / r.spurious[1] if r.spurious[1] else 0.0
    return (admissible, Rates._f(r.top1) + 0.25 * (Rates._f(r.both) + Rates._f(r.outside) - wrong),
            t.minimum, -1.0 if margin is None else margin, t.pair, -t.leftover, t.structure, -t.ceiling,
            -1.0 if partner is None else partner, -(1.0 if tight is None else tight))


def _selections(cases: Sequence[dict], parsed: Sequence[tuple[list[Stored], list[Stored]]], t: Thresholds
                ) -> dict[str, np.ndarray]:
    """Per case (arrays of ``len(cases)``), what ``rederive`` reads of ``t`` before the verdict: whether there is a
    first finding (``select.first_finding``), whether it is significant and the final selection (its pair where
    ``select.accept_pair`` takes it) a ``select.finding`` (its first effect not one the case's hold leaves weak),
    the final's residual left (per scalar, and as a fraction of the nominal's), the best's nominal residual per
    scalar, and what naming the final's effects would score."""
    n = len(cases)
    out = {k: np.zeros(n, dtype=bool) for k in ("has", "sig_best", "sig_final", "right_first", "both")}
    out.update({k: np.zeros(n) for k in ("after_n", "ratio", "before_n", "wrong", "named")})
    labels: list[str] = [""] * n
    for i, (c, (singles, pairs)) in enumerate(zip(cases, parsed)):
        cannot = weak(c)
        best, final = _select(singles, pairs, t, cannot)
        if best is None:
            continue
        found = final.label.split(" + ")
        labels[i] = final.label
        out["has"][i] = True
        out["sig_best"][i], out["sig_final"][i] = significant(best, t), finding(final, t, cannot)
        out["after_n"][i] = final.after / final.n
        out["ratio"][i] = final.after / final.before if final.before > 0 else math.inf
        out["before_n"][i] = best.before / best.n
        out["named"][i] = len(found)
        out["wrong"][i] = sum(f not in c["truth"] for f in found) if c["kind"] in ("one", "two") else len(found)
        out["right_first"][i] = found[0] in c["truth"]
        out["both"][i] = all(x in found for x in c["truth"])
    out["labels"] = np.array(labels, dtype=object)
    return out


def _fast_rates(kind: np.ndarray, sel: dict[str, np.ndarray], t: Thresholds, leftover: np.ndarray) -> Rates:
    """``rates`` from ``_selections`` under ``t`` (``leftover``: ``t.leftover_for`` each case's final label): the
    verdict of ``select.verdict`` on arrays."""
    explains = (sel["after_n"] <= t.ceiling) & ((sel["ratio"] <= leftover) | (sel["after_n"] <= t.floor))
    found = sel["has"] & sel["sig_final"] & explains
    unexplained = sel["has"] & ~found & (sel["sig_best"] | (sel["before_n"] > t.structure))
    effects = (kind == "one") | (kind == "two")
    two, nones = kind == "two", kind == "none"
    outside = ~effects & ~nones  # as in ``rates``: every other kind is held to ``unexplained``
    named = np.where(found, sel["named"], 0.0)
    wrong = np.where(found, sel["wrong"], 0.0)
    return Rates(top1=(int(np.sum(effects & found & sel["right_first"])), int(effects.sum())),
                 both=(int(np.sum(two & found & sel["both"])), int(two.sum())),
                 none=(int(np.sum(nones & ~found & ~unexplained)), int(nones.sum())),
                 outside=(int(np.sum(outside & unexplained)), int(outside.sum())),
                 spurious=(int(wrong.sum()), int(named.sum())))


def walk(cases: Sequence[dict], grid: dict[str, Iterable[float]] | None = None
         ) -> Iterator[tuple[Thresholds, Rates, tuple]]:
    """Every set of thresholds of ``grid`` (default ``GRID``) with what it gives on ``cases``, and its margins
    (``margin``, ``partner_margin``, ``leftover_factor``; None where left out).

    The grid is walked in two levels: the thresholds that decide the first finding and its pair (``minimum``,
    ``pair``, ``margin``, ``partner_margin``) select per case once, with ``select``'s own functions, and the
    verdict's thresholds are then tried on arrays over the cases (``rates`` is the plain rule, per case)."""
    grid = GRID if grid is None else grid
    names = [n for n in grid if n not in MARGINS]
    outer_names = [n for n in names if n in ("minimum", "pair")]
    inner_names = [n for n in names if n not in outer_names]
    gains, extra, lefts = absorbed(cases), spurious(cases), explained(cases)
    parsed = [_scores(c) for c in cases]
    kind = np.array([c["kind"] for c in cases], dtype=object)
    default = Thresholds()
    level = structure_for(cases) if "structure" not in grid else None
    if level is not None:
        default = dataclasses.replace(default, structure=level)
    for margin, partner in itertools.product(grid.get("margin", (None,)), grid.get("partner_margin", (None,))):
        for outer in itertools.product(*(grid[n] for n in outer_names)):
            chosen = dict(zip(outer_names, outer))
            if margin is not None:
                chosen["stricter"] = stricter_for(gains, chosen.get("minimum", default.minimum), margin)
            chosen["partners"] = () if partner is None else partners_for(extra, chosen.get("pair", default.pair),
                                                                         partner)
            sel = _selections(cases, parsed, dataclasses.replace(default, **chosen))
            labels, codes = np.unique(sel["labels"], return_inverse=True)  # "": no finding, whose leftover is unread
            leftovers: dict[tuple, np.ndarray] = {}  # per (leftover, tighter): t.leftover_for each case's final
            for tight in grid.get("leftover_factor", (None,)):
                for inner in itertools.product(*(grid[n] for n in inner_names)):
                    values = dict(chosen, **dict(zip(inner_names, inner)))
                    values["tighter"] = () if tight is None else tighter_for(
                        lefts, values.get("leftover", default.leftover), tight)
                    t = dataclasses.replace(default, **values)
                    if (t.leftover, t.tighter) not in leftovers:
                        leftovers[t.leftover, t.tighter] = np.array([t.leftover_for(x) for x in labels])[codes]
                    yield t, _fast_rates(kind, sel, t, leftovers[t.leftover, t.tighter]), (margin, partner, tight)


def calibrate(cases: Sequence[dict], *, none_rate: float = 0.95,
              grid: dict[str, Iterable[float]] | None = None) -> tuple[Thresholds, Rates]:
    """The thresholds of ``grid`` that maximise the top-1 rate plus a quarter of (the both-effects rate of two-effect
    cases, plus the outside-library cases' ``unexplained`` rate, less the fraction of wrong names among the effects
    named), with ``none`` answered on at least ``none_rate`` of the ``none`` cases; ties to the stricter. The set
    chosen (``walk``'s arrays) is checked against ``rates``, the plain rule, before it is returned."""
    best_key, best = None, None
    for t, r, margins in walk(cases, grid):
        key = _key(t, r, none_rate, margins)
        if best_key is None or key > best_key:
            best_key, best = key, (t, r)
    assert best is not None
    if rates(cases, best[0]) != best[1]:
        raise RuntimeError("calibrate: the array verdict disagrees with select's rule on the chosen thresholds")
    return best


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hyq_mj.blind.calibrate", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", nargs="+", help="results.json of blind runs on tuning seeds")
    p.add_argument("--none-rate", type=float, default=0.95, help="least fraction of none cases answered none")
    args = p.parse_args(argv)
    cases: list[dict] = []
    loops: dict[str, pathlib.Path] = {}  # each lab loop (``controller``; ``p`` where unrecorded): its first file
    for name in args.results:
        path = pathlib.Path(name)
        try:
            loaded = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            sys.stderr.write(f"{p.prog}: error: {path}: {error}\n")
            return 2
        needed = ("seed", "kind", "truth", "ranking", "scores")
        if not isinstance(loaded, list) or not all(isinstance(c, dict) for c in loaded):
            sys.stderr.write(f"{p.prog}: error: {path}: not a blind run's results.json with per-candidate scores\n")
            return 2
        for k, c in enumerate(loaded):
            missing = [key for key in needed if key not in c]
            if missing:
                sys.stderr.write(f"{p.prog}: error: {path}: case {k} has no {', '.join(missing)}: not a blind run's "
                                 "results.json with per-candidate scores\n")
                return 2
        reported = [c["seed"] for c in loaded if c["seed"] >= REPORTED]
        if reported:
            sys.stderr.write(f"{p.prog}: error: {path}: seeds {reported[:3]}... are in the reported range "
                             f"(>= {REPORTED}); "
                             "calibrate on tuning seeds only\n")
            return 2
        for c in loaded:
            loops.setdefault(str(c.get("controller", "p")), path)
        cases += loaded
    if len(loops) > 1:  # the valve opens differently under each loop, and so does what a candidate absorbs
        sys.stderr.write(f"{p.prog}: error: the results mix lab loops ("
                         f"{', '.join(f'{k} in {v}' for k, v in sorted(loops.items()))}): calibrate on one loop's "
                         "runs\n")
        return 2
    t, r = calibrate(cases, none_rate=args.none_rate)
    print(f"{len(cases)} tuning cases under the {next(iter(loops))} loop; default {rates(cases, Thresholds()).line()}")
    print(f"largest gains on the none cases: {', '.join(f'{n} {g:.2f}' for n, g in sorted(absorbed(cases).items()))}")
    print(f"largest further gains of a wrong second effect: "
          f"{', '.join(f'{n} {g:.2f}' for n, g in sorted(spurious(cases).items()))}")
    print(f"largest leftovers of a right finding: "
          f"{', '.join(f'{n} {g:.2f}' for n, g in sorted(explained(cases).items()))}")

    def table(entries) -> str:
        return ", ".join(f"{n} {m}" for n, m in entries) or "none"

    print(f"chosen minimum={t.minimum} stricter=({table(t.stricter)}) pair={t.pair} partners=({table(t.partners)}) "
          f"leftover={t.leftover} tighter=({table(t.tighter)}) structure={t.structure:g} ceiling={t.ceiling:g}: "
          f"{r.line()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
