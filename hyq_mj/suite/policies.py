"""The paper's controllers as dm_env policies: ``policy(time_step) -> action``.

Each policy is a ``PositionController`` (the digital PID of eq. 16-19, fixed or gain-scheduled, with the overlap
compensation) tracking joint references that it reads from the observation:

- ``hold``: ``target``, the posture to hold;
- ``track_walk``: ``reference``, the walking references;
- ``stand``: the posture that puts the trunk at ``target_height`` with the foot under the hip (``StandReference``:
  the leg's inverse kinematics, with the trunk's height above the leg's reach measured at the episode's first step).

``shipped(env)`` is the policy each task is shipped with (the gain-scheduled PID).
"""

from __future__ import annotations

from typing import Callable

import dm_env
import numpy as np
from dm_control.rl import control

from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.pid import PIDGains
from hyq_mj.control.position import PositionController
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.experiments.gait import forward_kinematics, inverse_kinematics

Reference = Callable[[dm_env.TimeStep], np.ndarray]


class StandReference:
    """Joint references (rad) that put the trunk at the observed ``target_height`` with the foot under the hip.

    On an episode's first step it measures the offset ``c`` between the trunk's height and the depth of the foot
    below the hip (``forward_kinematics``): the hip's height on the carriage, the foot's radius and the foot
    spring's compression. The depth asked of the leg is then ``target_height - c``, kept within 0.30-0.58 m (knee
    29°-120°), and the knee flexes symmetrically (hip = −knee / 2).
    """

    DEPTH = (0.30, 0.58)  # m

    def __init__(self) -> None:
        self.offset = 0.0
        self._last = (np.nan, np.zeros(2))  # (target height, references): the inverse kinematics once per target

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        obs = time_step.observation
        if time_step.first():
            _, z = forward_kinematics(obs["joint_angles"])
            self.offset = float(obs["trunk_height"][0] + z)
            self._last = (np.nan, np.zeros(2))
        height = float(obs["target_height"][0])
        if height != self._last[0]:
            depth = float(np.clip(height - self.offset, *self.DEPTH))
            self._last = (height, inverse_kinematics(0.0, -depth))
        return self._last[1].copy()


def observed(key: str) -> Reference:
    """The reference read as it is from the observation ``key``."""
    return lambda time_step: time_step.observation[key]


def task_reference(env: control.Environment) -> Reference:
    """The joint reference of ``env``'s task: ``reference`` (track_walk), ``target`` (hold), or the stand posture
    for ``target_height`` (stand)."""
    spec = env.observation_spec()
    for key in ("reference", "target"):
        if key in spec:
            return observed(key)
    if "target_height" in spec:
        return StandReference()
    raise ValueError(f"the task has no joint reference to track (observations: {sorted(spec)})")


class ControllerPolicy:
    """A ``PositionController`` tracking the task's joint reference (``task_reference``) on the observed joint
    angles; it resets itself on an episode's first step.

    Args:
      env: an environment of ``hyq_mj.suite``.
      gains: fixed ``PIDGains`` or ``Workspaces`` for gain scheduling (normalised command per rad).
      reference: ``time_step -> (2,) rad``; default ``task_reference(env)``.
      **options: keyword options of ``PositionController``; the sample time is the environment's control step.
    """

    def __init__(self, env: control.Environment, gains: PIDGains | Workspaces, reference: Reference | None = None,
                 **options) -> None:
        options.setdefault("sample_time", env.control_timestep())
        self.reference = task_reference(env) if reference is None else reference
        self.controller = PositionController(env.physics.simulator, gains, **options)

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        reference = self.reference(time_step)
        if time_step.first():
            self.controller.reset(reference)
        return self.controller(reference, time_step.observation["joint_angles"])


def classic(env: control.Environment, gains: PIDGains | None = None, **options) -> ControllerPolicy:
    """The classic digital PID: Table 2's PID 2 × the scale factors unless ``gains`` are given."""
    return ControllerPolicy(env, scaled_table()[CLASSIC] if gains is None else gains, **options)


def gain_scheduled(env: control.Environment, workspaces: Workspaces | None = None, **options) -> ControllerPolicy:
    """The position-scheduled PID: the paper's three workspaces unless ``workspaces`` are given."""
    return ControllerPolicy(env, Workspaces.paper() if workspaces is None else workspaces, **options)


def shipped(env: control.Environment) -> ControllerPolicy:
    """The policy every task is shipped with: the paper's gain-scheduled PID on the task's reference."""
    return gain_scheduled(env)
