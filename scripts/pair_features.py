"""Does anything a stored pair score keeps tell a true second effect from a wrong one, beyond the pair rule's?

``python scripts/pair_features.py RESULTS.json [...] [--low 0.1] [--rel 0.1]`` reads blind runs' ``results.json``
(stored with ``score._detail``: per-channel and per-window residuals and the fitted values and stds) and, for every
case whose first named effect is hidden in it, prints each pair fitted beside that first effect with what could
separate a true partner from a wrong one:

- ``further``: the fraction of what the first effect left that the pair removes (``select.accept_pair``'s figure);
- ``joint``: the same on the partner's own joint's channels (angle and both chamber pressures; every channel for a
  partner of the whole leg);
- ``max ch``: the most any one channel's residual fell, as a fraction of what the first effect left in it;
- ``win med``, ``win up``: the median fraction removed per held-out window, and the fraction of windows improved;
- ``rel std``: the std of the partner's first fitted parameter (a friction's Coulomb level) relative to its distance
  from the null value (small: identified).

It then scores a looser rule, "identified partner": the pair is kept where ``accept_pair`` keeps it, or where it
raises the score, removes at least ``--low`` of what the first effect left and its partner's ``rel std`` is at most
``--rel``. It prints both effects found (two-effect cases) and wrong names (every case) under the rule in the code and
under the looser one, from the stored scores alone (only the best-scored pair is judged, as the diagnosis does; the
verdict's other conditions, ``explains`` and the ceiling, are applied to the pair as stored). A tuning tool: run it
on tuning seeds only.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from hyq_mj.blind.calibrate import Stored
from hyq_mj.blind.score import Outcome, load
from hyq_mj.diagnose.candidates import candidates
from hyq_mj.diagnose.select import Thresholds, accept_pair, explains

JOINT_CHANNELS = {"hip": (0, 2, 3), "knee": (1, 4, 5)}
"""Channel indices of each joint (``compare.channels``: q_hip, q_knee, p_hip_A, p_hip_B, p_knee_A, p_knee_B)."""


def _fraction(before: np.ndarray, after: np.ndarray) -> float:
    total = float(np.sum(before))
    return (total - float(np.sum(after))) / total if total > 0 else 0.0


def features(single: dict, pair: dict, partner: str, nulls: dict[str, np.ndarray]) -> dict[str, float]:
    """The features of one stored pair score beside its stored single score (see the module)."""
    out = {"further": (single["floor"] - pair["floor"]) / single["floor"] if single["floor"] > 0 else 0.0}
    ch1, ch2 = np.asarray(single.get("channels", [])), np.asarray(pair.get("channels", []))
    if ch1.size and ch2.size:
        a, b = ch1[:, 1], ch2[:, 1]
        joint = partner.split("[")[1].split()[0].rstrip("]") if "[" in partner else ""
        idx = [i for i in JOINT_CHANNELS.get(joint, range(a.size)) if i < a.size]
        out["joint"] = _fraction(a[idx], b[idx])
        out["max ch"] = float(np.max(np.where(a > 0, (a - b) / np.where(a > 0, a, 1.0), 0.0)))
    w1, w2 = np.asarray(single.get("windows", [])), np.asarray(pair.get("windows", []))
    if w1.size and w2.size:
        a, b = w1[:, 1], w2[:, 1]
        per = np.where(a > 0, (a - b) / np.where(a > 0, a, 1.0), 0.0)
        out["win med"] = float(np.median(per))
        out["win up"] = float(np.mean(b < a))
    null = nulls.get(partner)
    values, stds = pair.get("values", []), pair.get("stds", [])
    if null is not None and len(values) >= null.size and len(stds) >= null.size:
        v, s = np.asarray(values[-null.size:]), np.asarray(stds[-null.size:])
        distance = abs(float(v[0] - null[0]))  # the first parameter: a friction's Coulomb level
        out["rel std"] = float(s[0]) / distance if distance > 0 else math.inf
    return out


def decide(o: Outcome, t: Thresholds, nulls: dict[str, np.ndarray], low: float | None, rel: float | None
           ) -> tuple[str, ...]:
    """The effects named for ``o`` when its best pair is judged by the code's rule (``low`` None) or the looser one:
    the pair where kept and it explains the residual, else the first effect where it does, else nothing."""
    pairs = {k: v for k, v in o.scores.items() if " + " in k and "score" in v}
    if not pairs:
        return o.found
    label, pair = max(pairs.items(), key=lambda kv: kv[1]["score"])
    first, partner = label.split(" + ")
    single = o.scores[first]
    keep = accept_pair(Stored.of(first, single), Stored.of(label, pair), t)
    if not keep and low is not None and pair["score"] > single["score"]:
        f = features(single, pair, partner, nulls)
        keep = f["further"] >= low and f.get("rel std", math.inf) <= rel
    if keep:
        return (first, partner) if explains(Stored.of(label, pair), t) else ()
    return (first,) if explains(Stored.of(first, single), t) else ()


def _separation(rows: list[tuple[bool, dict[str, float], bool, bool]], names: tuple[str, ...]) -> None:
    for n in names:
        true = np.array([f.get(n, math.nan) for t, f, *_ in rows if t])
        wrong = np.array([f.get(n, math.nan) for t, f, *_ in rows if not t])
        true, wrong = true[~np.isnan(true)], wrong[~np.isnan(wrong)]
        if not (true.size and wrong.size):
            print(f"  {n:8} true {true.size}, wrong {wrong.size}: nothing to compare")
            continue
        sign = -1.0 if n == "rel std" else 1.0
        auc = float(np.mean((sign * true[:, None] > sign * wrong[None, :])
                            + 0.5 * (true[:, None] == wrong[None, :])))
        print(f"  {n:8} true {np.min(true):.3g} to {np.max(true):.3g} (median {np.median(true):.3g}, {true.size}), "
              f"wrong {np.min(wrong):.3g} to {np.max(wrong):.3g} (median {np.median(wrong):.3g}, {wrong.size}), "
              f"AUC {auc:.2f}")


def _ending(o: Outcome, t: Thresholds) -> str:
    """Where a two-effect case's answer stopped short of both hidden effects (or that it found both)."""
    if all(x in o.found for x in o.truth):
        return "both found"
    pairs = {k: v for k, v in o.scores.items() if " + " in k and "score" in v}
    if not pairs:
        return "no pair fitted" + (" (a hidden effect named alone)" if o.top1 else "")
    first = next(iter(pairs)).split(" + ")[0]
    if first not in o.truth:
        return "pairs fitted beside a first effect not hidden"
    partner = next(x for x in o.truth if x != first)
    pair = pairs.get(f"{first} + {partner}")
    if pair is None:
        return "the hidden partner not among those fitted (second screen)"
    single = o.scores[first]
    if not pair["score"] > single["score"]:
        return "the hidden pair scored below the first effect alone"
    if max(pairs.values(), key=lambda v: v["score"]) is not pair:
        return "another pair scored above the hidden pair"
    if not accept_pair(Stored.of(first, single), Stored.of(f"{first} + {partner}", pair), t):
        return "the hidden pair turned down by the pair rule"
    return "the hidden pair kept but not explaining the residual"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", nargs="+", help="blind runs' results.json (stored with per-channel detail)")
    p.add_argument("--low", type=float, default=0.1, help="the looser rule's least further gain (default 0.1)")
    p.add_argument("--rel", type=float, default=0.1, help="the looser rule's most partner rel std (default 0.1)")
    args = p.parse_args()
    try:
        outcomes = [o for path in args.results for o in load(path)]
    except (OSError, ValueError) as error:
        sys.exit(f"pair_features: {error}")
    t = Thresholds()
    nulls = {c.label: c.null for c in candidates()}
    names = ("further", "joint", "max ch", "win med", "win up", "rel std")
    rows: list[tuple[bool, dict[str, float], bool, bool]] = []
    print(f"{'seed':>5} {'kind':5} {'pair':52} {'true':5} " + " ".join(f"{n:>8}" for n in names))
    for o in outcomes:
        if not o.found or o.found[0] not in o.truth:
            continue
        single = o.scores[o.found[0]]
        for label, s in o.scores.items():
            if not label.startswith(o.found[0] + " + ") or "score" not in s:
                continue
            partner = label.split(" + ")[1]
            f = features(single, s, partner, nulls)
            row = " ".join(f"{f.get(n, math.nan):8.3f}" for n in names)
            print(f"{o.seed:5d} {o.kind:5} {label[:52]:52} {str(partner in o.truth):5} {row}")
            kept = accept_pair(Stored.of(o.found[0], single), Stored.of(label, s), t)
            rows.append((partner in o.truth, f, kept, s["score"] > single["score"]))
    for title, subset in (("every pair", rows), ("pairs that raise the score and the code's rule turns down",
                                                 [r for r in rows if r[3] and not r[2]])):
        print(f"\nbeside a right first effect, {title}: true partners against wrong ones (AUC: the chance that a")
        print("true partner's figure is above a wrong one's; for rel std, below)")
        _separation(subset, names)
    print("\nwhere each two-effect case ends (stored scores):")
    tally: dict[str, list[int]] = {}
    for o in outcomes:
        if o.kind == "two":
            tally.setdefault(_ending(o, t), []).append(o.seed)
    for why, seeds in sorted(tally.items(), key=lambda kv: -len(kv[1])):
        print(f"  {len(seeds):3d}  {why}: {', '.join(map(str, seeds))}")
    reproduced = sum(decide(o, t, nulls, None, None) == o.found for o in outcomes)
    print(f"\nthe code's rule from the stored scores gives the stored answer in {reproduced}/{len(outcomes)} cases")
    for title, low, rel in (("the code's rule", None, None), (f"identified partner ({args.low}, {args.rel})",
                                                               args.low, args.rel)):
        named = {o.seed: decide(o, t, nulls, low, rel) for o in outcomes}
        two = [o for o in outcomes if o.kind == "two"]
        both = sum(all(x in named[o.seed] for x in o.truth) for o in two)
        wrong = sum(x not in o.truth for o in outcomes for x in named[o.seed])
        total = sum(len(named[o.seed]) for o in outcomes)
        print(f"{title}: both {both}/{len(two)}, wrong names {wrong}/{total}")


if __name__ == "__main__":
    main()
