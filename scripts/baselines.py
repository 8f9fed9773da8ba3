"""Side by side (issue 11): the nominal model, the diagnosis's named physics, every candidate fitted at once, and a
learned actuator network, judged by their open-loop angle error at fixed horizons.

For each hidden-truth scenario (a hip cross-piston leak, a knee friction, a turbulent leak from the knee's chamber
A to tank; each with the benchmark's stiff LuGre
bristles on both joints, simulated at 0.1 ms with sensor noise and encoder quantisation, as ``hyq_mj.blind`` makes
its cases) the script synthesises:

- a training recording of alternating chirp and step segments (``--segment`` s each, ``--train`` s in all, seeds
  100+), under the blind benchmark's lab loop (``--controller``, default the paper's PID 2); its first
  ``--fractions`` part trains each model;
- held-out tests: chirps and steps of other seeds (in distribution), the walking cycle (out of distribution:
  excitation), and chirps and steps with a 2 kg payload at the foot and with the pump's delivery halved (out of
  distribution: condition). For the condition the physics models are given the known change (its record added to
  their effects); the network runs as trained (it has no input for it; the payload, a rigid-body change, is in its
  MuJoCo model, the pump is not).

A last row, ``recorded forces``, is the network's floor: its MuJoCo path driven by the test recording's own measured
cylinder forces (what a perfect force prediction would leave). Every model starts from the state the test recording
measures at each start sample (``hyq_mj.baselines.compare``) and runs the recorded valve commands open loop; the
table gives the mean RMS angle error (rad) over the starts.

    python scripts/baselines.py [--scenarios leak,friction,turbulent] [--train 24] [--test 6] [--spacing 0.1] ...

A run of about a minute: ``--scenarios leak --train 8 --test 3 --spacing 0.5 --every-evaluations 3``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from hyq_mj.baselines import compare as C
from hyq_mj.baselines.actuator_net import NetOptions
from hyq_mj.blind.cases import REFERENCE_DROP, STIFF_BRISTLES
from hyq_mj.blind.synth import CONTROLLERS, Synthesis, reference, synthesise
from hyq_mj.engine import effects as fx
from hyq_mj.leg.scenes import CONTROL_TIMESTEP
from hyq_mj.recordings.base import Recording

BRISTLES = fx.LuGre(sigma0=(STIFF_BRISTLES, STIFF_BRISTLES), sigma1=(0.0, 0.0))
SCENARIOS = {
    "leak": (fx.InternalLeakage(conductance=(2e-13, 0.0)),),
    "friction": (fx.Friction(coulomb=(0.0, 80.0), static=(0.0, 120.0)),),
    # a leak from the knee's chamber A to tank with a turbulent (square-root) law, as the benchmark hides
    # external_leakage: 3e-13 m³/(s·Pa) at its 10 MPa reference drop
    "turbulent": (fx.TurbulentLeakage(coefficient=((0.0, 0.0), (3e-13 * REFERENCE_DROP / np.sqrt(2 * REFERENCE_DROP),
                                                                 0.0))),),
}
PAYLOAD = fx.PayloadMass(mass=2.0)
SUPPLY = fx.SupplyDroop(pump_flow=0.5)


def chirps_and_steps(duration: float, segment: float, seed: int) -> np.ndarray:
    """(T, 2) a reference of alternating chirp and step segments (``reference``'s, seeds ``seed``, ``seed + 1``,
    ...), the joins rounded by a 60 ms moving average as the blind benchmark's ``mix`` does."""
    n = int(round(duration / CONTROL_TIMESTEP))
    t = np.arange(1, n + 1) * CONTROL_TIMESTEP
    out = np.empty((n, 2))
    per = max(1, int(round(segment / CONTROL_TIMESTEP)))
    for i, a in enumerate(range(0, n, per)):
        part = slice(a, min(a + per, n))
        local = t[part] - t[a] + CONTROL_TIMESTEP
        out[part] = reference(("chirp", "steps")[i % 2], local, seed=seed + i)
    width = 60
    pad = np.concatenate([np.repeat(out[:1], width, 0), out, np.repeat(out[-1:], width, 0)])
    kernel = np.ones(width) / width
    out = np.column_stack([np.convolve(pad[:, j], kernel, mode="same") for j in range(2)])[width:-width]
    return out


def synthesise_reference(ref: np.ndarray, effects: tuple, seed: int, controller: str) -> Recording:
    """``hyq_mj.blind.synth.synthesise``'s recording (0.1 ms, two hydraulic substeps, sensor noise and
    quantisation) for a given reference (T, 2) rad, under the lab loop ``controller`` (``synth.CONTROLLERS``)."""
    return synthesise(Synthesis(seed=seed, effects=tuple(effects), controller=controller), ref=ref)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenarios", default="leak,friction,turbulent",
                        help=f"comma-separated, of {', '.join(SCENARIOS)}")
    parser.add_argument("--train", type=float, default=24.0, help="training recording, s")
    parser.add_argument("--segment", type=float, default=2.0, help="chirp and step segments of the recordings, s")
    parser.add_argument("--test", type=float, default=6.0, help="each test recording, s")
    parser.add_argument("--spacing", type=float, default=0.1, help="between the start samples, s")
    parser.add_argument("--fractions", default="0.1,1.0", help="of the training recording, comma-separated")
    parser.add_argument("--every-evaluations", type=int, default=12, help="the every-candidate fit's rollouts")
    parser.add_argument("--net-samples", type=int, default=20000, help="the network's training samples at most")
    parser.add_argument("--net-iterations", type=int, default=100, help="the network's training epochs at most")
    parser.add_argument("--controller", default="paper", choices=CONTROLLERS,
                        help="the recordings' lab loop (default paper, the blind benchmark's)")
    args = parser.parse_args()
    t_all = time.perf_counter()
    names = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    unknown = [s for s in names if s not in SCENARIOS]
    if unknown:
        parser.error(f"unknown scenario {unknown[0]!r} (known: {', '.join(SCENARIOS)})")
    try:
        fractions = [float(f) for f in args.fractions.split(",")]
    except ValueError:
        parser.error(f"--fractions must be numbers separated by commas, got {args.fractions!r}")
    try:
        horizons = C.HorizonOptions(spacing=args.spacing)
        net_options = NetOptions(max_samples=args.net_samples, max_iter=args.net_iterations)
    except ValueError as error:
        parser.error(str(error))
    tests = ("in distribution", "walk OOD", "payload OOD", "supply OOD")
    results: dict[tuple[str, str, str, float], np.ndarray] = {}
    failed: dict[tuple[str, str, str, float], int] = {}
    notes: list[str] = []
    kinds = ("nominal", "named physics", "every candidate", "actuator network", "recorded forces")
    loop = args.controller
    try:
        for scenario in names:
            truth = SCENARIOS[scenario] + (BRISTLES,)
            t0 = time.perf_counter()
            train = synthesise_reference(chirps_and_steps(args.train, args.segment, 100), truth, 100, loop)
            recs = {
                "in distribution": (synthesise_reference(chirps_and_steps(args.test, args.segment, 200), truth, 200,
                                                         loop), ()),
                "walk OOD": (synthesise(Synthesis(excitation="walk", duration=args.test, effects=truth, seed=300,
                                                  controller=loop)), ()),
                "payload OOD": (synthesise_reference(chirps_and_steps(args.test, args.segment, 400),
                                                     C.with_condition(truth, (PAYLOAD,)), 400, loop), (PAYLOAD,)),
                "supply OOD": (synthesise_reference(chirps_and_steps(args.test, args.segment, 500),
                                                    C.with_condition(truth, (SUPPLY,)), 500, loop), (SUPPLY,)),
            }
            for rec, _ in recs.values():  # a test too short for the horizons fails here, before any fitting
                C.start_samples(rec, horizons, depth=NetOptions().depth)
            print(f"[{scenario}] recordings synthesised in {time.perf_counter() - t0:.0f} s", flush=True)
            for fraction in fractions:
                part = C.sliced(train, fraction)
                models = [C.PhysicsModel("nominal"),
                          C.named_physics(part),
                          C.every_candidate(part, max_evaluations=args.every_evaluations),
                          C.network(part, options=net_options),
                          C.RecordedForces()]
                for kind, model in zip(kinds, models):
                    line = (f"[{scenario}, {fraction:.0%} = {part.duration:.1f} s] {kind}: built in "
                            f"{model.elapsed_s:.0f} s")
                    if model.note:
                        line += f"; {model.note}"
                    if isinstance(model, C.PhysicsModel) and kind != "nominal":
                        line += "; effects " + (", ".join(str(e) for e in model.effects) or "none")
                    print(line, flush=True)
                    notes.append(line)
                    for test in tests:
                        rec, condition = recs[test]
                        err = C.horizon_errors(rec, model, condition=condition, options=horizons)
                        results[(scenario, kind, test, fraction)] = err.mean
                        failed[(scenario, kind, test, fraction)] = err.failed
    except ValueError as error:  # what the library refuses of the options (a test too short for the horizon, ...)
        parser.error(str(error))
    wall = time.perf_counter() - t_all
    print()
    print("Open-loop RMS joint-angle error, rad (mean over start points; both joints), hidden truth per column")
    print(f"train: chirps+steps {args.train:g} s (fractions of it), tests {args.test:g} s each, starts every "
          f"{args.spacing:g} s; lab loop {args.controller}")
    print("condition OOD: physics models get the known PayloadMass(2 kg) / SupplyDroop(pump 0.5) added; the network "
          "runs as trained (payload in its MuJoCo bodies, no input for the pump)")
    head = f"{'model':<17} {'judged on':<16} {'horizon':>7} {'data':>5}" + "".join(f" {s:>10}" for s in names)
    print(head)
    print("-" * len(head))
    for kind in kinds:
        for test in tests:
            for h_i, h in enumerate(horizons.horizons):
                for fraction in fractions:
                    cells = []
                    for s in names:
                        v = results[(s, kind, test, fraction)][h_i]
                        bad = failed[(s, kind, test, fraction)]
                        cells.append(f"{v:10.4f}" + ("" if not bad else f"({bad}x)"))
                    print(f"{kind:<17} {test:<16} {h:>6g}s {fraction:>5.0%}" + "".join(f" {c:>10}" for c in cells))
    print("(Nx): N start points whose simulation failed, left out of the mean (a fitted model the engine refuses "
          "fails at every start)")
    print("recorded forces: not a model, the network's floor: its MuJoCo path driven by the test's own measured "
          "cylinder forces")
    print(f"wall time {wall:.0f} s ({wall / 60:.1f} min), load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
