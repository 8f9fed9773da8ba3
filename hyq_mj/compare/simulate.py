"""Running the windows of a replay as rows of one engine batch."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.sensors import SensorNoise
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.restart import restart
from hyq_mj.engine.rollout import rollout
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.hydraulics.params import HydraulicParams

STATE = ("q_hip", "q_knee", "dq_hip", "dq_knee", "p_hip_A", "p_hip_B", "p_knee_A", "p_knee_B", "p_supply")
"""The columns of a start-state vector: angles (rad), velocities (rad/s), chamber and supply pressures (Pa)."""

MIN_PRESSURE = 5e3  # Pa absolute: a start pressure is kept above this (the vapour clamp is 2 kPa)
MAX_PRESSURE = 9e7  # Pa: and below this (a reset accepts up to 1e8)
MAX_SPEED = 60.0  # rad/s


def model_effects(effects: Sequence[Effect]) -> tuple[Effect, ...]:
    """The effects a replay simulates: sensor noise is left out (a prediction is the noise-free signal)."""
    return tuple(e for e in effects if not isinstance(e, SensorNoise))


def make_engine(scene: str, nsim: int, params: HydraulicParams | None, effects: Sequence[Effect]) -> Engine:
    """An engine of ``nsim`` rows of one model."""
    return Engine(scene, nsim, params=params, effects=model_effects(effects))


def clip_states(engine: Engine, x: np.ndarray) -> np.ndarray:
    """Start states (R, 9) kept where a reset accepts them: angles inside the joint ranges, bounded speeds and
    pressures."""
    out = np.array(x, dtype=float)
    lo, hi = engine.index.joint_range[:, 0], engine.index.joint_range[:, 1]
    out[:, 0:2] = np.clip(out[:, 0:2], lo, hi)
    out[:, 2:4] = np.clip(out[:, 2:4], -MAX_SPEED, MAX_SPEED)
    out[:, 4:9] = np.clip(out[:, 4:9], MIN_PRESSURE, MAX_PRESSURE)
    return out


def start(engine: Engine, x: np.ndarray, spool: np.ndarray, spool_velocity: np.ndarray) -> None:
    """Re-start every row of ``engine`` at its state ``x`` (R, 9), clipped where a reset accepts it, with its
    spool (R, 2) and spool velocity (R, 2) (``engine.restart``)."""
    x = clip_states(engine, x)
    restart(engine, q=x[:, 0:2], dq=x[:, 2:4], pressures=x[:, 4:8].reshape(-1, 2, 2), spool=spool,
            spool_velocity=spool_velocity, supply_pressure=x[:, 8])


def simulate(engine: Engine, x: np.ndarray, spool: np.ndarray, spool_velocity: np.ndarray,
             commands: np.ndarray) -> Trajectory:
    """Re-start every row at its state and run its commands.

    Args:
      engine: R rows.
      x: (R, 9) start states in ``STATE`` order.
      spool, spool_velocity: (R, 2) the spools at the start (from the command history).
      commands: (R, n, 2) normalised valve commands of the n steps after the start.

    Returns:
      the ``Trajectory`` (R, n, ...) as the rows' sensor models (a delay, an offset) report it.
    """
    start(engine, x, spool, spool_velocity)
    return rollout(commands, engine=engine, reset=False, sensors=any(row.sensors for row in engine.rows))
