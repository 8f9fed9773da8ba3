"""Accuracy of the default 1 kHz run against a reference with a 10× finer MuJoCo step and 20× finer hydraulics.

Prints the NRMSE (RMS error over the reference signal's range) of the joint angles and the chamber pressures for
the two scenarios of ``hyq_mj.experiments.accuracy``. Targets: 1 % on angles, 2 % on pressures.

    python scripts/accuracy.py
"""

from __future__ import annotations


from hyq_mj import Simulator
from hyq_mj.experiments import accuracy as v
from hyq_mj.experiments.metrics import nrmse


def main() -> None:
    print(f"{'scenario':<24}{'angle NRMSE % (hip, knee)':>28}{'pressure NRMSE % (hA, hB, kA, kB)':>40}")
    worst_q = worst_p = 0.0
    for name, scenario in (("closed-loop sine, 3 s", v.closed_loop_sine), ("open-loop valves, 2 s", v.open_loop)):
        fast = scenario(Simulator())
        ref = scenario(v.reference_simulator())
        eq = 100 * nrmse(fast.q, ref.q)
        ep = 100 * nrmse(fast.pressures.reshape(-1, 4), ref.pressures.reshape(-1, 4))
        worst_q, worst_p = max(worst_q, eq.max()), max(worst_p, ep.max())
        qs = ", ".join(f"{e:.3f}" for e in eq)
        ps = ", ".join(f"{e:.3f}" for e in ep)
        print(f"{name:<24}{qs:>28}{ps:>40}")
    print(f"worst: angles {worst_q:.3f} % (target 1 %), pressures {worst_p:.3f} % (target 2 %)")


if __name__ == "__main__":
    main()
