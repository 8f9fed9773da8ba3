"""Reference scenarios for checking the integration scheme: the default 1 kHz run against a much finer one."""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np

from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.engine import rollout
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.experiments.gait import HOME

# HOME (rad): the keyframe's posture (-30°, 60°), which both scenarios start from and move around
SINE_AMPLITUDE = math.radians(15.0)  # rad
SINE_FREQUENCY = 0.5  # Hz
TRACKING_GAINS = PIDGains(kp=(0.2, 0.2), ki=(2.0, 2.0), kd=(0.0, 0.0))  # 1/rad, 1/(rad·s), s/rad (× 10 V)
DEADBAND_WIDTH = 0.005  # band of the overlap compensation


@dataclasses.dataclass(frozen=True)
class Trace:
    """A recorded run, sampled after every 1 ms step. Shapes: (T,), (T, 2), (T, 2, 2), (T,)."""

    time: np.ndarray
    q: np.ndarray
    pressures: np.ndarray
    supply_pressure: np.ndarray


def record(sim: Simulator, policy: Callable[[float, np.ndarray], np.ndarray], duration: float) -> Trace:
    """Run ``policy(t, q) -> u`` (time s, angles rad) for ``duration`` seconds from the current state, recording
    every step."""
    n = int(round(duration / CONTROL_TIMESTEP))
    traj = rollout.closed_loop(lambda k, m: policy(m.time[0, -1], m.q[0, -1]), n, engine=sim.engine, reset=False)
    return Trace(traj.time[0], traj.q[0], traj.pressures[0], traj.supply_pressure[0])


def sine_reference(t: float) -> np.ndarray:
    """(2,) joint references, rad: ±15° sines at 0.5 Hz about ``HOME``, knee in antiphase."""
    s = SINE_AMPLITUDE * math.sin(2.0 * math.pi * SINE_FREQUENCY * t)
    return HOME + np.array([s, -s])


def closed_loop_sine(sim: Simulator, duration: float = 3.0) -> Trace:
    """Closed-loop tracking of ``sine_reference`` under a PID with overlap compensation on both joints."""
    sim.reset(HOME)
    controller = PositionController(sim, TRACKING_GAINS, deadband_width=DEADBAND_WIDTH)
    return record(sim, lambda t, q: controller(sine_reference(t), q), duration)


def open_loop_command(t: float) -> np.ndarray:
    """(2,) smooth valve commands that keep both pistons inside their stroke: sines just beyond the overlap."""
    ramp = min(t / 0.2, 1.0)
    return ramp * np.array([0.34 * math.sin(2.0 * math.pi * 2.0 * t), 0.34 * math.sin(2.0 * math.pi * 2.5 * t + 1.0)])


def open_loop(sim: Simulator, duration: float = 2.0) -> Trace:
    """Open-loop smooth valve commands from ``HOME``."""
    sim.reset(HOME)
    return record(sim, lambda t, q: open_loop_command(t), duration)


def reference_simulator(scene: str = "fixed", **kwargs) -> Simulator:
    """A simulator with a 10× finer MuJoCo step and a 20× finer hydraulic step than the default."""
    return Simulator(scene, timestep=CONTROL_TIMESTEP / 10, hydraulic_substeps=2, **kwargs)
