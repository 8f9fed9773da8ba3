"""The paper's controllers as dm_env policies: ``policy(time_step) -> action``."""

from __future__ import annotations

import dm_env
import numpy as np
from dm_control.rl import control

from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.control.scheduling import Workspaces


class ControllerPolicy:
    """A ``PositionController`` that reads the joint angles and the task's reference (``reference`` on
    ``track_walk``, ``target`` on ``hold``) from the observation, and resets itself on an episode's first step.

    Args:
      env: an environment of ``hyq_mj.suite``.
      gains: fixed ``PIDGains`` or ``Workspaces`` for gain scheduling (normalised command per rad).
      **options: keyword options of ``PositionController``; the sample time is the environment's control step.
    """

    def __init__(self, env: control.Environment, gains: PIDGains | Workspaces, **options) -> None:
        options.setdefault("sample_time", env.control_timestep())
        self.controller = PositionController(env.physics.simulator, gains, **options)
        spec = env.observation_spec()
        self.key = next((k for k in ("reference", "target") if k in spec), None)
        if self.key is None:
            raise ValueError(f"the task has no joint reference to track (observations: {sorted(spec)})")

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        obs = time_step.observation
        if time_step.first():
            self.controller.reset(obs[self.key])
        return self.controller(obs[self.key], obs["joint_angles"])


def pid(env: control.Environment, gains: PIDGains | None = None, **options) -> ControllerPolicy:
    """The classic digital PID: Table 2's PID 2 × the scale factors unless ``gains`` are given."""
    return ControllerPolicy(env, scaled_table()[CLASSIC] if gains is None else gains, **options)


def gain_scheduled(env: control.Environment, workspaces: Workspaces | None = None, **options) -> ControllerPolicy:
    """The position-scheduled PID: the paper's three workspaces unless ``workspaces`` are given."""
    return ControllerPolicy(env, Workspaces.paper() if workspaces is None else workspaces, **options)
