"""Domain ``hyq_leg``: the hydraulic HyQ leg in dm_control, on the table or on the slider.

The action is the two valve commands (hip, knee), normalised (× 10 V), bounded to [-1, 1] per valve; the physics
step is 1 ms and so is the default control step. Every task observes the joint angles and velocities, the four
chamber pressures, the supply pressure and the spool positions, plus what it asks for (below). Rewards are dense
and smooth (dm_control's ``rewards.tolerance``, Gaussian fall-off), in [0, 1] at every step. A zero action (valves
centred) holds the leg where it starts; each task moves its goal away from there, so only a controller earns much.

Tasks (every draw comes from the task's ``random``, so a seed fixes the episode; a "step of U(a, b)" is a move by
a uniform magnitude in a random direction, reversed where it would leave the range):

``hold`` (fixed scene, 6 s)
    Hold a posture that changes every 2 s, with a payload at the foot and pushes. The leg starts at rest at a
    posture drawn uniformly from the box hip −50°...+10°, knee 40°...100° (model convention), with the chambers at
    the pressures that hold the bare leg. Each target, the first included, is the previous one (the start posture)
    moved per joint by a step of U(10°, 25°) within the box. A payload of U(0, 2) kg is then fixed to the foot
    (the foot body's mass: it acts through gravity and inertia; the bare leg is 2.3 kg). In each 2 s period the
    foot is pushed once, for 0.1 s from U(0.5, 1.8) s into the period, by a horizontal force of U(20, 60) N,
    forward or back. Observes ``target`` (2,), rad. Reward: the product over the two joints of
    ``tolerance(|q - target|, bounds=(0, 2°), margin=10°)``.

``track_walk`` (fixed scene, 4 s: two cycles)
    Track the walking references of the paper's Fig. 5 (``CycloidGait``), from rest on the reference at t = 0.
    Observes ``reference`` (2,), rad. Reward: the product over the two joints of ``tolerance(|q - reference|,
    bounds=(0, 2°), margin=20°)``. It draws nothing (the paper's experiment): the gain-scheduled policy reproduces
    ``python -m hyq_mj.run`` exactly.

``stand`` (slider scene, 6 s)
    Hold the trunk (the slider's carriage) at a height that changes every 2 s, with a payload on the trunk and
    pushes, the foot on the floor. The leg starts at rest within ±5° of the standing posture (hip −30°, knee 60°:
    the trunk near 0.53 m), the foot on the floor, the chambers at the pressures that hold the bare leg. A payload
    of U(0, 5) kg is then added to the trunk (7.5 kg bare). Each target height, the first included, is the
    previous one (the start height) moved by a step of U(7, 11) cm within 0.36-0.59 m. In each 2 s period the trunk
    is pushed once, for 0.2 s from U(0.5, 1.7) s into the period, by a vertical force of U(30, 80) N, up or down.
    Observes ``target_height``, ``trunk_height`` and ``foot_height`` (1,) each, m. Reward:
    ``tolerance(trunk_height - target_height, bounds=(-1 cm, 1 cm), margin=5 cm)``.

The payload and the pushes are not observed. A target changes when a control step reaches the change's time: that
step's reward is scored on the old target, the observation after it shows the new one, which the next step is scored
on.

``Physics`` integrates the hydraulics with every 1 ms MuJoCo step through ``hyq_mj.Simulator`` (the same code as
everywhere else) and is the only code here that touches the model; the tasks use its accessors.
"""

from __future__ import annotations

import collections

import mujoco as mj
import numpy as np
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards
from dm_env import specs

from hyq_mj.leg import scenes as leg_model
from hyq_mj.experiments.gait import JOINT_RANGE
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.engine.simulator import CONTROL_TIMESTEP, Simulator
from hyq_mj.experiments.gait import CycloidGait
from hyq_mj.experiments.accuracy import HOME

SUITE = containers.TaggedTasks()
DEFAULT_TIME_LIMIT = 4.0  # s, track_walk: two walking cycles
HOLD_TIME_LIMIT = 6.0  # s, hold and stand: three targets
SWITCH_PERIOD = 2.0  # s between target changes in hold and stand
_EPS = 0.5 * CONTROL_TIMESTEP  # s: tolerance of the event times against MuJoCo's accumulated time


class Physics(mujoco.Physics):
    """dm_control physics of the leg whose ``step`` also advances the valves, chambers and supply.

    ``set_control`` takes the valve commands (hip, knee) in [-1, 1]; MuJoCo's own ``ctrl`` holds the cylinder forces
    the hydraulics compute. ``set_payload`` and ``push`` are the tasks' disturbances.
    """

    _sim: Simulator
    _command: np.ndarray
    _nominal_mass: np.ndarray
    _trunk_body: int

    @classmethod
    def load(cls, scene: str, params: HydraulicParams | None = None) -> "Physics":
        """The physics of ``scene_<scene>.xml`` with hydraulic parameters ``params``."""
        physics = cls.from_xml_path(str(leg_model.scene_path(scene)))
        physics._sim = Simulator(scene, params, mujoco_objects=(physics.model.ptr, physics.data.ptr))
        physics._command = np.zeros(2)
        physics._nominal_mass = physics.model.body_mass.copy()
        slider = physics._sim.index.slider_qpos  # the carriage is the body of the slider joint
        joints = np.flatnonzero(physics.model.jnt_qposadr == slider) if slider >= 0 else []
        physics._trunk_body = int(physics.model.jnt_bodyid[joints[0]]) if len(joints) else -1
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

    # --- disturbances ------------------------------------------------------------------------------------------
    @property
    def foot_body(self) -> int:
        """Id of the foot body."""
        return int(self._sim.index.foot_body)

    @property
    def trunk_body(self) -> int:
        """Id of the slider's carriage (the trunk); a ``ValueError`` on the fixed scene."""
        if self._trunk_body < 0:
            raise ValueError("the fixed scene has no trunk: load the slider scene")
        return self._trunk_body

    def set_payload(self, body: int, mass: float) -> None:
        """Make ``body``'s mass its nominal mass plus ``mass`` kg (at its centre of mass), every other body nominal.

        Derived constants are recomputed on a scratch ``MjData``: this physics' state is left as it was (call it
        before or after ``reset_leg``; the holding pressures of a reset are those of the masses at that moment).
        """
        if not (np.isfinite(mass) and mass >= 0):
            raise ValueError(f"payload mass must be a finite number >= 0 kg, got {mass!r}")
        masses = self._nominal_mass.copy()
        masses[body] += mass
        self.model.body_mass[:] = masses
        mj.mj_setConst(self.model.ptr, mj.MjData(self.model.ptr))

    def payload(self) -> np.ndarray:
        """(nbody,) the mass added to each body, kg."""
        return self.model.body_mass - self._nominal_mass

    def push(self, body: int, force: np.ndarray) -> None:
        """Apply ``force`` (3,), N, world frame, at ``body``'s centre of mass from the next step on, every other
        body free (zero clears the push). MuJoCo's reset clears it too."""
        self.data.xfrc_applied[:] = 0.0
        self.data.xfrc_applied[body, :3] = force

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


_LEG_OBSERVATIONS = (("joint_angles", 2), ("joint_velocities", 2), ("chamber_pressures", 4),
                     ("supply_pressure", 1), ("spool_positions", 2))


class _LegTask(base.Task):
    """Common parts: the valve-command action and the leg's observations; ``task_observations`` names the task's
    own (name, size) after them."""

    task_observations: tuple[tuple[str, int], ...] = ()

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        return specs.BoundedArray((2,), np.float64, np.full(2, -1.0), np.full(2, 1.0), name="valve_commands")

    def observation_spec(self, physics: Physics) -> collections.OrderedDict:
        return collections.OrderedDict((name, specs.Array((size,), np.float64, name=name))
                                       for name, size in _LEG_OBSERVATIONS + self.task_observations)

    def _leg_observations(self, physics: Physics) -> collections.OrderedDict:
        obs = collections.OrderedDict()
        obs["joint_angles"] = physics.joint_angles()
        obs["joint_velocities"] = physics.joint_velocities()
        obs["chamber_pressures"] = physics.chamber_pressures()
        obs["supply_pressure"] = physics.supply_pressure()
        obs["spool_positions"] = physics.spool_positions()
        return obs


class _Disturbed(_LegTask):
    """A goal redrawn every ``period`` s and one push per period on a body, starting within ``push_window`` (a
    fraction of the period) and lasting ``push_duration`` s; subclasses draw the goal and the push.

    Events are keyed to the physics' time at the start of a control step (``before_step``: the push, and the goal the
    step is scored against) and after it (``after_step``: a new goal, observed after the step and scored on the
    next).
    """

    period: float
    push_window: tuple[float, float]
    push_duration: float

    def _start_schedule(self, physics: Physics) -> None:
        self._scored = self._goal()
        self._next_switch = self.period
        self._draw_push(0.0)
        physics.push(self._push_body(physics), np.zeros(3))

    def _draw_push(self, start: float) -> None:
        t0 = start + self.period * self.random.uniform(*self.push_window)
        self._push = (t0, t0 + self.push_duration, self._draw_push_force())

    def before_step(self, action, physics: Physics) -> None:
        self._scored = self._goal()
        t = physics.time()
        t0, t1, force = self._push
        physics.push(self._push_body(physics), force if t0 - _EPS <= t < t1 - _EPS else np.zeros(3))
        super().before_step(action, physics)

    def after_step(self, physics: Physics) -> None:
        if physics.time() >= self._next_switch - _EPS:
            self._draw_goal()
            self._draw_push(self._next_switch)
            self._next_switch += self.period
        super().after_step(physics)

    def _goal(self) -> np.ndarray:
        """A copy of the goal in force (the one the next step is scored against)."""
        raise NotImplementedError

    def _push_body(self, physics: Physics) -> int:
        raise NotImplementedError

    def _draw_push_force(self) -> np.ndarray:
        raise NotImplementedError

    def _draw_goal(self) -> None:
        raise NotImplementedError


class Hold(_Disturbed):
    """Hold a posture that changes every ``period`` s against a payload at the foot and pushes (fixed scene).

    Args:
      box: ((hip_lo, hip_hi), (knee_lo, knee_hi)) rad, where the start posture and the targets lie.
      change: (lo, hi) rad, the step of each joint's target from the previous (the start posture for the first).
      payload: (lo, hi) kg added to the foot per episode.
      push: (lo, hi) N, the horizontal push's magnitude, forward or back, once per period for 0.1 s.
      period: s between target changes.
      random: seed or ``numpy.random.RandomState``.
    """

    task_observations = (("target", 2),)
    push_window = (0.25, 0.9)  # of the period
    push_duration = 0.1  # s

    def __init__(self, box=np.radians([[-50.0, 10.0], [40.0, 100.0]]),
                 change: tuple[float, float] = np.radians([10.0, 25.0]), payload: tuple[float, float] = (0.0, 2.0),
                 push: tuple[float, float] = (20.0, 60.0), period: float = SWITCH_PERIOD, random=None) -> None:
        self.box = _posture_box(box)
        self.change = _interval(change, "change", 0.0, 0.5 * float(np.min(np.diff(self.box, axis=1))),
                                "rad (at most half the box's narrower side)")
        self.payload_range = _interval(payload, "payload", 0.0, 20.0, "kg")
        self.push_range = _interval(push, "push", 0.0, 500.0, "N")
        self.period = _number(period, "period", 0.5, 1e3, "s")
        super().__init__(random=random)

    def initialize_episode(self, physics: Physics) -> None:
        start = self.random.uniform(self.box[:, 0], self.box[:, 1])
        physics.reset_leg(start)
        physics.set_payload(physics.foot_body, self.random.uniform(*self.payload_range))
        self.target = start
        self._draw_goal()
        self._start_schedule(physics)
        super().initialize_episode(physics)

    def _draw_goal(self) -> None:
        self.target = np.array([_step_within(self.random, self.target[j], self.change, *self.box[j])
                                for j in range(2)])

    def _goal(self) -> np.ndarray:
        return self.target.copy()

    def _push_body(self, physics: Physics) -> int:
        return physics.foot_body

    def _draw_push_force(self) -> np.ndarray:
        magnitude = self.random.uniform(*self.push_range) * self.random.choice([-1.0, 1.0])
        return np.array([magnitude, 0.0, 0.0])

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._leg_observations(physics)
        obs["target"] = self.target.copy()
        return obs

    def get_reward(self, physics: Physics) -> float:
        return _joint_reward(physics.joint_angles(), self._scored, np.radians(10.0))


class TrackWalk(_LegTask):
    """Track the walking references of the paper's Fig. 5 (fixed scene). Starts at rest on the reference at t = 0;
    reward from the tracking error: 1 within 2°, falling off over 20°."""

    task_observations = (("reference", 2),)

    def __init__(self, gait: CycloidGait = CycloidGait(), random=None) -> None:
        if not isinstance(gait, CycloidGait):
            raise TypeError(f"gait must be a hyq_mj.experiments.gait.CycloidGait, got {type(gait).__name__}")
        self.gait = gait
        self._cache = (np.nan, np.zeros(2))
        super().__init__(random=random)

    def reference(self, physics: Physics) -> np.ndarray:
        """(2,) joint references at the physics' time, rad."""
        t = physics.data.time
        if t != self._cache[0]:
            self._cache = (t, self.gait.joint_angles(t))
        return self._cache[1].copy()

    def initialize_episode(self, physics: Physics) -> None:
        physics.reset_leg(self.gait.joint_angles(0.0))
        super().initialize_episode(physics)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._leg_observations(physics)
        obs["reference"] = self.reference(physics)
        return obs

    def get_reward(self, physics: Physics) -> float:
        return _joint_reward(physics.joint_angles(), self.reference(physics), np.radians(20.0))


class Stand(_Disturbed):
    """Hold the trunk at a height that changes every ``period`` s, with a payload on the trunk and pushes (slider
    scene, foot contact).

    Args:
      heights: (lo, hi) m, where the target heights lie.
      change: (lo, hi) m, the step of the target from the previous (the start height for the first).
      payload: (lo, hi) kg added to the trunk per episode.
      push: (lo, hi) N, the vertical push's magnitude, up or down, once per period for 0.2 s.
      period: s between target changes.
      random: seed or ``numpy.random.RandomState``.
    """

    task_observations = (("target_height", 1), ("trunk_height", 1), ("foot_height", 1))
    push_window = (0.25, 0.85)  # of the period
    push_duration = 0.2  # s

    def __init__(self, heights: tuple[float, float] = (0.36, 0.59), change: tuple[float, float] = (0.07, 0.11),
                 payload: tuple[float, float] = (0.0, 5.0), push: tuple[float, float] = (30.0, 80.0),
                 period: float = SWITCH_PERIOD, random=None) -> None:
        self.heights = _interval(heights, "heights", 0.3, 0.6, "m (the leg's reach on the slider)")
        self.change = _interval(change, "change", 0.0, 0.5 * (self.heights[1] - self.heights[0]),
                                "m (at most half the span of heights)")
        self.payload_range = _interval(payload, "payload", 0.0, 20.0, "kg")
        self.push_range = _interval(push, "push", 0.0, 500.0, "N")
        self.period = _number(period, "period", 0.5, 1e3, "s")
        super().__init__(random=random)

    def initialize_episode(self, physics: Physics) -> None:
        physics.reset_leg(HOME + self.random.uniform(-np.radians(5), np.radians(5), 2))
        physics.set_payload(physics.trunk_body, self.random.uniform(*self.payload_range))
        self.height = float(np.clip(physics.trunk_height(), *self.heights))
        self._draw_goal()
        self._start_schedule(physics)
        super().initialize_episode(physics)

    def _draw_goal(self) -> None:
        self.height = _step_within(self.random, self.height, self.change, *self.heights)

    def _goal(self) -> np.ndarray:
        return np.array([self.height])

    def _push_body(self, physics: Physics) -> int:
        return physics.trunk_body

    def _draw_push_force(self) -> np.ndarray:
        magnitude = self.random.uniform(*self.push_range) * self.random.choice([-1.0, 1.0])
        return np.array([0.0, 0.0, magnitude])

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = self._leg_observations(physics)
        obs["target_height"] = np.array([self.height])
        obs["trunk_height"] = np.array([physics.trunk_height()])
        obs["foot_height"] = np.array([physics.foot_height()])
        return obs

    def get_reward(self, physics: Physics) -> float:
        return float(rewards.tolerance(physics.trunk_height() - self._scored[0], bounds=(-0.01, 0.01), margin=0.05))


def _joint_reward(q: np.ndarray, target: np.ndarray, margin: float) -> float:
    """1 with both joints within 2° of the target, a Gaussian fall-off to 0.1 at ``margin`` beyond (product over
    the joints)."""
    error = np.abs(np.asarray(q) - target)
    return float(np.prod(rewards.tolerance(error, bounds=(0, np.radians(2.0)), margin=margin)))


def _step_within(random: np.random.RandomState, value: float, change: tuple[float, float], lo: float,
                 hi: float) -> float:
    """``value`` moved by a step of U(change) in a random direction, reversed where it would leave [lo, hi]
    (and clipped to it)."""
    step = random.uniform(*change) * random.choice([-1.0, 1.0])
    if not lo <= value + step <= hi:
        step = -step
    return float(np.clip(value + step, lo, hi))


def _number(value, name: str, lo: float, hi: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not lo <= value <= hi:
        raise ValueError(f"{name} must be a number in [{lo}, {hi}] {unit}, got {value!r}")
    return float(value)


def _interval(value, name: str, lo: float, hi: float, unit: str) -> tuple[float, float]:
    try:
        pair = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        pair = np.zeros(0)
    if pair.shape != (2,) or not np.all(np.isfinite(pair)) \
            or not lo - 1e-12 <= pair[0] <= pair[1] <= hi + 1e-12:
        raise ValueError(f"{name} must be an interval (lo, hi) with {lo} <= lo <= hi <= {hi} {unit}, got {value!r}")
    return float(pair[0]), float(pair[1])


def _posture_box(value) -> np.ndarray:
    """((hip_lo, hip_hi), (knee_lo, knee_hi)) rad, inside the joint ranges."""
    try:
        box = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        box = np.zeros(0)
    lo, hi = JOINT_RANGE[:, 0], JOINT_RANGE[:, 1]
    if box.shape != (2, 2) or not np.all(np.isfinite(box)) or np.any(box[:, 0] > box[:, 1]) \
            or np.any(box[:, 0] < lo) or np.any(box[:, 1] > hi):
        raise ValueError(f"box must be ((hip_lo, hip_hi), (knee_lo, knee_hi)) in rad within the joint ranges "
                         f"{np.degrees(JOINT_RANGE).round(0).tolist()} deg, got {value!r}")
    return box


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
def hold(time_limit: float = HOLD_TIME_LIMIT, random=None, environment_kwargs: dict | None = None,
         params: HydraulicParams | None = None, **task_kwargs) -> control.Environment:
    """Hold a posture that changes every 2 s, with a payload at the foot and pushes, on the table (``Hold``'s
    keyword arguments pass through)."""
    return _environment("fixed", Hold(random=random, **task_kwargs), time_limit, environment_kwargs, params)


@SUITE.add()
def track_walk(time_limit: float = DEFAULT_TIME_LIMIT, random=None, environment_kwargs: dict | None = None,
               params: HydraulicParams | None = None, gait: CycloidGait = CycloidGait()) -> control.Environment:
    """Track the walking cycle on the table."""
    return _environment("fixed", TrackWalk(gait, random=random), time_limit, environment_kwargs, params)


@SUITE.add()
def stand(time_limit: float = HOLD_TIME_LIMIT, random=None, environment_kwargs: dict | None = None,
          params: HydraulicParams | None = None, **task_kwargs) -> control.Environment:
    """Hold the trunk at a height that changes every 2 s, with a payload on the trunk and pushes, on the slider
    (``Stand``'s keyword arguments pass through)."""
    return _environment("slider", Stand(random=random, **task_kwargs), time_limit, environment_kwargs, params)
