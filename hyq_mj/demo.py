"""``python -m hyq_mj.demo``: a closed-loop hold and a short move of the leg, printing the read-outs.

The leg starts at rest, holds its posture under PID control for 0.5 s, moves both joints by a smooth
(minimum-jerk) 20° step in 1 s, and holds again for 0.5 s. Every 100 ms it prints the joint angles and their
references, the chamber and supply pressures, the spool positions, the cylinder forces and the joint torques.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.engine import rollout
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.experiments.accuracy import DEADBAND_WIDTH, HOME, TRACKING_GAINS

MOVE = np.radians([20.0, -20.0])  # rad: hip back, knee straighter
MOVE.flags.writeable = False
HOLD, TRAVEL = 0.5, 1.0  # s


def reference(t: float) -> np.ndarray:
    """Joint references (2,), rad: hold, minimum-jerk move by ``MOVE`` over ``TRAVEL`` seconds, hold."""
    s = min(max((t - HOLD) / TRAVEL, 0.0), 1.0)
    return HOME + MOVE * (10 * s**3 - 15 * s**4 + 6 * s**5)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hyq_mj.demo", description=__doc__.splitlines()[0])
    parser.add_argument("--scene", choices=("fixed", "slider"), default="fixed", help="leg on a table or on the slider")
    args = parser.parse_args(argv)
    sim = Simulator(args.scene)
    sim.reset(HOME)
    controller = PositionController(sim, TRACKING_GAINS, deadband_width=DEADBAND_WIDTH)
    gains: PIDGains = controller.pid.gains
    print(f"hyq_mj: HyQ leg, scene '{args.scene}', 1 kHz; PID kp={gains.kp} 1/rad (x10 V) with overlap compensation")
    print("angles in the model convention: hip 0° with the femur straight down, positive swinging back; knee 0° with "
          "the leg straight, positive flexing (the paper's are offset: see hyq_mj.leg.conventions)")
    print(f"{'t s':>5} {'hip deg':>8} {'ref':>6} {'knee deg':>9} {'ref':>6} {'hip pA/pB MPa':>14} {'knee pA/pB MPa':>15} "
          f"{'pS MPa':>7} {'spool':>12} {'force N':>13} {'torque N·m':>13}")
    n = int(round((2 * HOLD + TRAVEL) / CONTROL_TIMESTEP))
    start = time.perf_counter()
    first = 0.0

    def policy(k: int, measured: Trajectory) -> np.ndarray:
        nonlocal first
        if k == 1:
            first = time.perf_counter() - start  # includes compiling the kernel on a first run
        return controller(reference(measured.time[0, -1]), measured.q[0, -1])

    def report(_: int) -> None:  # every 100 steps, from the live read-outs
        q, rd, p = np.degrees(sim.q), np.degrees(reference(sim.time)), sim.pressures / 1e6
        print(f"{sim.time:5.2f} {q[0]:8.2f} {rd[0]:6.1f} {q[1]:9.2f} {rd[1]:6.1f} {p[0, 0]:7.2f}/{p[0, 1]:<6.2f} "
              f"{p[1, 0]:8.2f}/{p[1, 1]:<6.2f} {sim.supply_pressure / 1e6:7.2f} "
              f"{sim.spool[0]:6.3f} {sim.spool[1]:6.3f} {sim.cylinder_force[0]:6.0f}{sim.cylinder_force[1]:7.0f} "
              f"{sim.joint_torque[0]:6.1f}{sim.joint_torque[1]:7.1f}")

    traj = rollout.closed_loop(policy, n, engine=sim.engine, reset=False, progress=report)
    errors = np.array([reference(t) for t in traj.time[0]]) - traj.q[0]
    wall = time.perf_counter() - start
    if first > 0.2:
        print(f"(the first step took {first:.1f} s: numba compiled the hydraulic kernel; later runs use its cache)")
        wall -= first
    rms = np.degrees(np.sqrt(np.mean(errors**2, axis=0)))
    final = np.degrees(errors[-1])
    print(f"tracking error RMS: hip {rms[0]:.2f}°, knee {rms[1]:.2f}°; final: hip {final[0]:+.2f}°, knee {final[1]:+.2f}°")
    print(f"{sim.time:.1f} s simulated in {wall:.2f} s wall time ({sim.time / wall:.0f}× real time)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
