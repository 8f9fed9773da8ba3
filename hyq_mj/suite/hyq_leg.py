"""Domain ``hyq_leg``: the hydraulic HyQ leg in dm_control, on the table or on the slider.

``Physics`` integrates the hydraulics with every 1 ms MuJoCo step through ``hyq_mj.Simulator`` (the same code as
everywhere else) and is the only code here that touches the model; the tasks use its accessors.
"""

from __future__ import annotations

import collections

import numpy as np
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards
from dm_env import specs

from hyq_mj import model as leg_model
from hyq_mj.geometry import JOINT_RANGE
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.trajectory import CycloidGait
from hyq_mj.verification import HOME

SUITE = containers.TaggedTasks()
DEFAULT_TIME_LIMIT = 10.0  # s


class Physics(mujoco.Physics):
    """dm_control physics of the leg whose ``step`` also advances the valves, chambers and supply.

    ``set_control`` takes the valve commands (hip, knee) in [-1, 1]; MuJoCo's own ``ctrl`` holds the cylinder forces
    the hydraulics compute.
    """

    _sim: Simulator
    _command: np.ndarray

    @classmethod
    def load(cls, scene: str, params: HydraulicParams | None = None) -> "Physics":
        """The physics of ``scene_<scene>.xml`` with hydraulic parameters ``params``."""
        physics = cls.from_xml_path(str(leg_model.scene_path(scene)))
        physics._sim = Simulator(scene, params, mujoco_objects=(physics.model.ptr, physics.data.ptr))
        physics._command = np.zeros(2)
        return physics

    @property
    def simulator(self) -> Simulator:
        """The ``hyq_mj.Simulator`` driving this physics' model and data."""
        return self._sim

    def set_control(self, control: np.ndarray) -> None:
        """Valve commands (2,), normalised (× 10 V); beyond ±1 saturates."""
        command = np.asarray(control, dtype=float)
        if command.shape != (2,) or not np.all(np.isfinite(command)):
            raise ValueError(f"the action must be two finite valve commands (hip, knee), got {control!r}")
        self._command = command

    def step(self, nstep: int = 1) -> None:
        """Advance ``nstep`` × 1 ms, mechanics and hydraulics together."""
        with self.check_invalid_state():
            for _ in range(nstep):
                self._sim.step(self._command)

    def reset_leg(self, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        """Put the leg at rest (or ``dq``) at ``q`` (rad), the valves centred, the pressures holding it."""
        self._sim.reset(q, dq)
        self._command = np.zeros(2)

    # --- accessors: the only place the tasks learn about the leg -------------------------------------------------
    def joint_angles(self) -> np.ndarray:
        """(2,) hip and knee angles, rad (model convention)."""
        return self._sim.q

    def joint_velocities(self) -> np.ndarray:
        """(2,) rad/s."""
        return self._sim.dq

    def chamber_pressures(self) -> np.ndarray:
        """(4,) hip A, hip B, knee A, knee B, Pa absolute."""
        return self._sim.pressures.ravel()

    def supply_pressure(self) -> np.ndarray:
        """(1,) Pa absolute."""
        return np.array([self._sim.supply_pressure])

    def spool_positions(self) -> np.ndarray:
        """(2,) normalised spool positions."""
        return self._sim.spool

    def trunk_height(self) -> float:
        """Height of the slider carriage, m (0 on the fixed scene)."""
        i = self._sim.index.slider_qpos
        return float(self.data.qpos[i]) if i >= 0 else 0.0

    def foot_height(self) -> float:
        """Height of the foot's lowest point above the floor, m."""
        idx = self._sim.index
        return float(self.data.geom_xpos[idx.foot_geom, 2] - self.model.geom_size[idx.foot_geom, 0])


class _LegTask(base.Task):
    """Common parts: the valve-command action and the leg's observations."""

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        return specs.BoundedArray((2,), float, -1.0, 1.0, name="valve_commands")

    def _leg_observations(self, physics: Physics) -> collections.OrderedDict:
        obs = collections.OrderedDict()
        obs["joint_angles"] = physics.joint_angles()
        obs["joint_velocities"] = physics.joint_velocities()
        obs["chamber_pressures"] = physics.chamber_pressures()
        obs["supply_pressure"] = physics.supply_pressure()
        obs["spool_positions"] = physics.spool_positions()
        return obs


class Hold(_LegTask):
    """Hold a posture against gravity (fixed scene). Starts within ±5° of the target; reward 1 within 1°."""

    def __init__(self, target: np.ndarray = HOME, random=None) -> None:
        self.target = _posture(target, "target")
        super().__init__(random=random)

    def initialize_episode(self, physics: Physics) -> None:
        physics.reset_leg(self.target + self.random.uniform(-np.radians(5), np.radians(5), 2))
        super().initialize_episode(physics)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._leg_observations(physics)
        obs["target"] = self.target.copy()
        return obs

    def get_reward(self, physics: Physics) -> float:
        error = np.abs(physics.joint_angles() - self.target)
        return float(np.prod(rewards.tolerance(error, bounds=(0, np.radians(1.0)), margin=np.radians(10.0))))


class TrackWalk(_LegTask):
    """Track the walking references of the paper's Fig. 5 (fixed scene). Starts at rest on the reference at t = 0;
    reward from the tracking error: 1 within 2°, falling off over 20°."""

    def __init__(self, gait: CycloidGait = CycloidGait(), random=None) -> None:
        if not isinstance(gait, CycloidGait):
            raise TypeError(f"gait must be a hyq_mj.trajectory.CycloidGait, got {type(gait).__name__}")
        self.gait = gait
        super().__init__(random=random)

    def reference(self, physics: Physics) -> np.ndarray:
        """(2,) joint references at the physics' time, rad."""
        return self.gait.joint_angles(physics.data.time)

    def initialize_episode(self, physics: Physics) -> None:
        physics.reset_leg(self.gait.joint_angles(0.0))
        super().initialize_episode(physics)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._leg_observations(physics)
        obs["reference"] = self.reference(physics)
        return obs

    def get_reward(self, physics: Physics) -> float:
        error = np.abs(physics.joint_angles() - self.reference(physics))
        return float(np.prod(rewards.tolerance(error, bounds=(0, np.radians(2.0)), margin=np.radians(20.0))))


class Stand(_LegTask):
    """Stand on the floor with the trunk at a height (slider scene, foot contact). Reward 1 within 2 cm."""

    def __init__(self, height: float = 0.5, random=None) -> None:
        if not (isinstance(height, (int, float)) and 0.15 <= height <= 0.95):
            raise ValueError(f"height must be a trunk height in [0.15, 0.95] m (the slider's travel), got {height!r}")
        self.height = float(height)
        super().__init__(random=random)

    def initialize_episode(self, physics: Physics) -> None:
        physics.reset_leg(HOME + self.random.uniform(-np.radians(5), np.radians(5), 2))
        super().initialize_episode(physics)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._leg_observations(physics)
        obs["trunk_height"] = np.array([physics.trunk_height()])
        obs["foot_height"] = np.array([physics.foot_height()])
        return obs

    def get_reward(self, physics: Physics) -> float:
        return float(rewards.tolerance(physics.trunk_height() - self.height, bounds=(-0.02, 0.02), margin=0.2))


def _posture(value: np.ndarray, name: str) -> np.ndarray:
    """Two finite joint angles (rad) at least 5° inside the joint ranges (the task starts within ±5°)."""
    try:
        q = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        q = np.zeros(0)
    margin = np.radians(5.0)
    lo, hi = JOINT_RANGE[:, 0] + margin, JOINT_RANGE[:, 1] - margin
    if q.shape != (2,) or not np.all(np.isfinite(q)) or np.any(q < lo) or np.any(q > hi):
        raise ValueError(f"{name} must be two joint angles (hip, knee) in rad within [{np.degrees(lo).round(0)}, "
                         f"{np.degrees(hi).round(0)}] deg, got {value!r}")
    return q


def _environment(scene: str, task: base.Task, time_limit: float, environment_kwargs: dict | None,
                 params: HydraulicParams | None) -> control.Environment:
    kwargs = dict(environment_kwargs or {})
    if "n_sub_steps" in kwargs:
        raise ValueError("give control_timestep (a multiple of 1 ms), not n_sub_steps: the physics step is 1 ms")
    kwargs.setdefault("control_timestep", CONTROL_TIMESTEP)
    steps = kwargs["control_timestep"] / CONTROL_TIMESTEP
    if not (steps >= 1 and abs(steps - round(steps)) < 1e-9):
        raise ValueError(f"control_timestep must be a whole multiple of 1 ms, got {kwargs['control_timestep']!r} s")
    return control.Environment(Physics.load(scene, params), task, time_limit=time_limit, **kwargs)


@SUITE.add()
def hold(time_limit: float = DEFAULT_TIME_LIMIT, random=None, environment_kwargs: dict | None = None,
         params: HydraulicParams | None = None, target: np.ndarray = HOME) -> control.Environment:
    """Hold a posture against gravity on the table."""
    return _environment("fixed", Hold(target, random=random), time_limit, environment_kwargs, params)


@SUITE.add()
def track_walk(time_limit: float = DEFAULT_TIME_LIMIT, random=None, environment_kwargs: dict | None = None,
               params: HydraulicParams | None = None, gait: CycloidGait = CycloidGait()) -> control.Environment:
    """Track the walking cycle on the table."""
    return _environment("fixed", TrackWalk(gait, random=random), time_limit, environment_kwargs, params)


@SUITE.add()
def stand(time_limit: float = DEFAULT_TIME_LIMIT, random=None, environment_kwargs: dict | None = None,
          params: HydraulicParams | None = None, height: float = 0.5) -> control.Environment:
    """Stand on the floor with the trunk at a height, on the slider."""
    return _environment("slider", Stand(height, random=random), time_limit, environment_kwargs, params)
