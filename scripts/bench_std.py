"""How well the fitted parameters' std covers their errors on blind cases (issue 11: an uncertainty for every fitted
parameter).

``python scripts/bench_std.py [--controller paper|p] SEED [SEED ...]`` diagnoses each blind case and, for every
effect found whose truth has the candidate's own law, prints one JSON line: the relative error of the fitted
magnitude and its relative std by the two estimates ``diagnose.fit.variances`` gives and ``diagnose.fit`` takes the
larger of (Gauss-Newton, ``gn``; the windows-as-clusters sandwich, ``sandwich``), then how many errors lie within
2 std by each. It wraps ``diagnose.fit._std`` to see both.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import hyq_mj.diagnose.fit as fitting
from hyq_mj.blind.cases import case
from hyq_mj.blind.synth import CONTROLLERS, synthesise
from hyq_mj.diagnose.run import diagnose


def _both(r3: np.ndarray, jac: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P,), (P,): the Gauss-Newton and the sandwich std that ``fit._std`` takes the larger of."""
    return tuple(np.sqrt(np.maximum(v, 0.0)) for v in fitting.variances(r3, jac, counts))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("seeds", nargs="+", type=int, help="blind cases' seeds")
    p.add_argument("--controller", default="paper", choices=CONTROLLERS,
                   help="the recordings' lab loop (default paper, the blind benchmark's; the README's P-loop "
                        "figures were measured with p)")
    args = p.parse_args()
    seen: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    plain = fitting._std

    def spy(r3, jac, counts):
        out = plain(r3, jac, counts)
        seen[out.tobytes()] = _both(r3, jac, counts)
        return out

    fitting._std = spy
    rows = []
    for seed in args.seeds:
        c = case(seed, controller=args.controller)
        d = diagnose(synthesise(c.synthesis))
        if d.verdict != "found" or d.selected is None:
            print(json.dumps({"seed": seed, "verdict": d.verdict}), flush=True)
            continue
        labels = [x.label for x in d.selected.fit.candidates]
        gn, sandwich = seen[np.concatenate(d.selected.fit.std).tobytes()]
        for t in c.truths:
            if not t.same_law or t.label not in labels:
                continue
            i = labels.index(t.label)
            at = sum(len(x.keys) for x in d.selected.fit.candidates[:i])
            row = {"seed": seed, "label": t.label,
                   "error": abs(float(d.selected.fit.values[i][0]) - t.value) / abs(t.value),
                   "gn": float(gn[at]) / abs(t.value), "sandwich": float(sandwich[at]) / abs(t.value)}
            rows.append(row)
            print(json.dumps(row), flush=True)
    if rows:
        print(f"within 2 std: Gauss-Newton {sum(r['error'] <= 2 * r['gn'] for r in rows)}, the larger of the two "
              f"{sum(r['error'] <= 2 * max(r['gn'], r['sandwich']) for r in rows)}, of {len(rows)}")


if __name__ == "__main__":
    main()
