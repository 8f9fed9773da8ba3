"""Where forward selection misses the second effect of a two-effect blind case: in the search, or beyond its rule?

``python scripts/pair_oracle.py --seeds 250-259 [--duration 4]`` draws each seed's two-effect case (the blind
benchmark's ``case(seed, kinds=("two",))``: development seeds, not the reported 2700 and up), diagnoses it, and
where the answer is not both hidden effects, fits the true pair as the diagnosis fits a pair: the training windows
restarted under the truth and profiled, the pair refitted from the hidden values (``run._refit``), judged on the
held-out windows from start states restarted under the fit. It prints whether that pair would pass forward
selection's rule against the diagnosis's best single finding (``select.accept_pair``: a higher score and at least
``Thresholds.pair`` of what the single left removed). Passing, the miss is the search's (the screen did not rank
the partner, or the pair fit stopped short of it); failing, the true pair refitted locally from the truth does not
pass either (the second effect hides under the first one's leftover or the model-form residual). The true pair
starts from the truth, so this bounds what this pair fit reaches, not every search, and it is not a method.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hyq_mj.blind.cases import Truth, case
from hyq_mj.blind.synth import synthesise
from hyq_mj.diagnose import run as R
from hyq_mj.diagnose.candidates import Candidate, candidates, model
from hyq_mj.diagnose.select import accept_pair, finding, first_finding, score


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def _start(t: Truth, by: dict[str, Candidate]) -> tuple[Candidate, np.ndarray]:
    """The candidate of a hidden effect and its hidden value in the candidate's parameters (a friction's Coulomb
    level, no viscous part)."""
    c = by[t.label]
    return c, np.array([t.value, 0.0] if t.name == "friction" else [t.value])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--seeds", default="250-259", help="development seeds: a,b,c or a-b (default 250-259)")
    p.add_argument("--duration", type=float, default=4.0, help="seconds per recording (default 4, as the benchmark)")
    args = p.parse_args()
    try:
        seeds = _seeds(args.seeds)
    except ValueError:
        p.error(f"--seeds must be whole numbers, a,b,c or a-b, got {args.seeds!r}")
    if not args.duration > 0:
        p.error(f"--duration must be a number of seconds > 0, got {args.duration}")
    by = {c.label: c for c in candidates()}
    tally = {"both": 0, "search": 0, "rule": 0, "no first": 0}
    for seed in seeds:
        c = case(seed, duration=args.duration, kinds=("two",))
        truth = [t.label for t in c.truths]
        t0 = time.perf_counter()
        d = R.diagnose(synthesise(c.synthesis))
        found = [x.label for x in d.selected.fit.candidates] if d.verdict == "found" else []
        line = (f"seed {seed} {c.synthesis.excitation}: hidden {' + '.join(truth)}; "
                f"{d.verdict} {' + '.join(found)}")
        best = first_finding(d.ranking, d.thresholds, d.weak)
        if set(found) == set(truth):
            tally["both"] += 1
            print(f"{line}: both ({time.perf_counter() - t0:.0f} s)", flush=True)
            continue
        if best is None or not finding(best, d.thresholds, d.weak):  # forward selection starts from a finding
            tally["no first"] += 1
            print(f"{line}: no single finding to pair with ({time.perf_counter() - t0:.0f} s)", flush=True)
            continue
        parts = sorted((_start(t, by) for t in c.truths), key=lambda q: q[0].label != best.fit.candidates[0].label)
        effects = model(parts)
        own = d.train.restarted(effects).profiled(effects)
        true_pair = R._refit(own, [q[0] for q in parts], [q[1] for q in parts], R.Options())
        h0, hp = d.held.restarted_many([(), true_pair.effects])
        s = score(h0, [true_pair], restarted=[hp])[0]
        further = (best.after - s.after) / best.after if best.after > 0 else 0.0
        passes = accept_pair(best, s, d.thresholds)
        tally["search" if passes else "rule"] += 1
        print(f"{line}: best single {best.label} (gain {best.gain:.4f}); the true pair refitted from the truth: "
              f"gain {s.gain:.4f}, removes {further:.2f} of what the single left, "
              f"{'passes' if passes else 'fails'} the pair rule ({time.perf_counter() - t0:.0f} s)", flush=True)
    print("both found {both}; missed, the true pair passing the rule (the search's miss) {search}; missed, the true "
          "pair failing it {rule}; no single finding to start from {no first}".format(**tally))


if __name__ == "__main__":
    main()
