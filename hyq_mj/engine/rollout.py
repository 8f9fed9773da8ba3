"""``rollout``: N simulations under given commands (open loop) or under a controller per row (closed loop), every
read-out recorded as (N, T, ...) arrays in a ``Trajectory``, as ``mujoco.rollout`` does for MuJoCo alone."""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

from hyq_mj._jit import jit
from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class InitialState:
    """Where each row starts; every field is for all rows or per row, ``None`` for the default of ``Engine.reset``.

    Attributes:
      q: (2,) or (N, 2) joint angles, rad.
      dq: (2,) or (N, 2) joint velocities, rad/s.
      pressures: (2, 2) or (N, 2, 2) chamber pressures [joint, A/B], Pa absolute.
      spool: (2,) or (N, 2) spool positions, normalised.
      spool_velocity: (2,) or (N, 2) spool velocities, 1/s.
    """

    q: np.ndarray | None = None
    dq: np.ndarray | None = None
    pressures: np.ndarray | None = None
    spool: np.ndarray | None = None
    spool_velocity: np.ndarray | None = None

    def apply(self, engine: Engine) -> None:
        """Reset ``engine`` to this state."""
        engine.reset(self.q, self.dq, pressures=self.pressures, spool=self.spool,
                     spool_velocity=self.spool_velocity)


@jit
def _record(k: int, time: np.ndarray, command: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, state: np.ndarray,
            ctrl: np.ndarray, qadr: np.ndarray, dofadr: np.ndarray, t: np.ndarray, u: np.ndarray, q: np.ndarray,
            dq: np.ndarray, p: np.ndarray, ps: np.ndarray, z: np.ndarray, hf: np.ndarray, cf: np.ndarray,
            v: np.ndarray, flows: np.ndarray, relief: np.ndarray, qp: np.ndarray) -> None:
    """Sample ``k`` of every read-out of N rows, copied into the (N, T, ...) arrays ``t`` ... ``qp`` (the fields
    of ``Trajectory`` in order) from the engine's state (N, STATE_SIZE), commands (N, 2), MuJoCo's ``time`` (N,),
    ``qpos`` (N, nq), ``qvel`` (N, nv) and ``ctrl`` (N, nu); ``qadr``, ``dofadr`` (2,) the joints' addresses."""
    for i in range(state.shape[0]):
        t[i, k] = time[i]
        ps[i, k] = state[i, L.PS]
        relief[i, k] = state[i, L.RELIEF_FLOW]
        for j in range(2):
            o = j * L.JOINT_STATE
            u[i, k, j] = command[i, j]
            q[i, k, j] = qpos[i, qadr[j]]
            dq[i, k, j] = qvel[i, dofadr[j]]
            p[i, k, j, 0] = state[i, o + L.PA]
            p[i, k, j, 1] = state[i, o + L.PB]
            z[i, k, j] = state[i, o + L.Z]
            hf[i, k, j] = state[i, o + L.FORCE]
            cf[i, k, j] = ctrl[i, j]
            v[i, k, j] = state[i, o + L.VELOCITY]
            flows[i, k, j, 0] = state[i, o + L.FLOW_A]
            flows[i, k, j, 1] = state[i, o + L.FLOW_B]
        for m in range(qpos.shape[1]):
            qp[i, k, m] = qpos[i, m]


FIELDS = ("time", "command", "q", "dq", "pressures", "supply_pressure", "spool", "hydraulic_force", "cylinder_force",
          "piston_velocity", "chamber_flows", "relief_flow", "qpos")
"""The read-outs a ``Recorder`` samples, in ``_record``'s order (every field of ``Trajectory``)."""


class Recorder:
    """Preallocated (N, T, ...) arrays filled from an engine after each step, by one compiled copy per step."""

    def __init__(self, engine: Engine, nstep: int) -> None:
        n = engine.nsim
        self.engine = engine
        shapes = {"time": (), "command": (2,), "q": (2,), "dq": (2,), "pressures": (2, 2), "supply_pressure": (),
                  "spool": (2,), "hydraulic_force": (2,), "cylinder_force": (2,), "piston_velocity": (2,),
                  "chamber_flows": (2, 2), "relief_flow": (), "qpos": (engine.model.nq,)}
        self.arrays = {name: np.empty((n, nstep, *shapes[name])) for name in FIELDS}
        self._out = tuple(self.arrays[name] for name in FIELDS)
        self._qadr = np.asarray(engine.index.qpos, dtype=np.int64)
        self._dofadr = np.asarray(engine.index.dof, dtype=np.int64)

    def record(self, k: int) -> None:
        """Sample ``k`` of every read-out: the engine's state now."""
        e = self.engine
        _record(k, e.time, e.command, e._qpos, e._qvel, e.state, e._ctrl, self._qadr, self._dofadr, *self._out)

    def trajectory(self, upto: int | None = None) -> Trajectory:
        return Trajectory(**{k: v[:, :upto] for k, v in self.arrays.items()})


def sensed(trajectory: Trajectory, engine: Engine) -> Trajectory:
    """``trajectory`` as each row's sensor effects report it (rows with the same sensors are treated together)."""
    parts = []
    for i, row in enumerate(engine.rows):
        part = trajectory.rows(slice(i, i + 1))
        for effect in row.sensors:
            part = effect.sense(part)
        parts.append(part)
    return parts[0] if len(parts) == 1 else Trajectory.concatenate(parts)


def _start(engine: Engine, initial: InitialState | None, reset: bool) -> None:
    if reset:
        (initial or InitialState()).apply(engine)
    elif initial is not None:
        raise ValueError("initial is given but reset=False: give one or the other")


def _engine(engine: Engine | None, nsim: int, scene: str, params: object, effects: object,
            nthread: int | None) -> Engine:
    if engine is not None:
        if not isinstance(engine, Engine):
            raise TypeError(f"engine must be a hyq_mj.engine.Engine, got {type(engine).__name__}")
        if engine.nsim != nsim:
            raise ValueError(f"the engine has {engine.nsim} rows but the inputs are for {nsim}")
        return engine
    return Engine(scene, nsim, params=params, effects=effects, nthread=nthread)


def rollout(
    commands: np.ndarray,
    *,
    scene: str = "fixed",
    params: HydraulicParams | Sequence[HydraulicParams] | None = None,
    effects: Sequence[Effect] | Sequence[Sequence[Effect]] = (),
    initial: InitialState | None = None,
    engine: Engine | None = None,
    reset: bool = True,
    sensors: bool = False,
    nthread: int | None = None,
) -> Trajectory:
    """N open-loop simulations under ``commands``, recorded after every step.

    Args:
      commands: (N, T, 2) valve commands per row and step, normalised (or (T, 2), one row).
      scene, params, effects, nthread: the engine to build (see ``Engine``), unless ``engine`` is given.
      initial: each row's start (default: at rest in the ``home`` keyframe).
      engine: an engine to run (its rows must match N); it is reset to ``initial`` first.
      reset: False continues ``engine`` from its current state (``initial`` must then be None).
      sensors: return what the rows' sensor effects report (delay, offset, noise) instead of the truth.

    Returns:
      the ``Trajectory``, arrays (N, T, ...).
    """
    u = np.asarray(commands)
    if u.dtype == bool or u.dtype == object:
        raise ValueError(f"commands must be numbers, got dtype {u.dtype}")
    u = u.astype(float)
    if u.ndim == 2:
        u = u[None]
    if u.ndim != 3 or u.shape[2] != 2 or u.shape[1] < 1:
        raise ValueError(f"commands must have shape (N, T, 2) or (T, 2), got {np.shape(commands)}")
    if not np.all(np.isfinite(u)):
        raise ValueError("commands must be finite")
    e = _engine(engine, u.shape[0], scene, params, effects, nthread)
    _start(e, initial, reset)
    rec = Recorder(e, u.shape[1])
    np.clip(u, -1.0, 1.0, out=u)
    for k in range(u.shape[1]):
        e.command[:] = u[:, k]
        e.advance()
        rec.record(k)
    out = rec.trajectory()
    return sensed(out, e) if sensors else out


Policy = Callable[[int, Trajectory], np.ndarray]


def closed_loop(
    policy: Policy,
    nstep: int,
    *,
    nsim: int = 1,
    scene: str = "fixed",
    params: HydraulicParams | Sequence[HydraulicParams] | None = None,
    effects: Sequence[Effect] | Sequence[Sequence[Effect]] = (),
    initial: InitialState | None = None,
    engine: Engine | None = None,
    reset: bool = True,
    nthread: int | None = None,
    history: int = 64,
    progress: Callable[[int], None] | None = None,
) -> Trajectory:
    """N simulations under a controller, recorded after every step.

    Before step ``k`` the policy is called as ``policy(k, measured)`` and returns (N, 2) valve commands (or (2,)
    for all rows); ``measured`` is a ``Trajectory`` of the last samples up to the current state (the state at
    reset first, then each step's), as the rows' sensor effects report them: its last sample
    (``measured.q[:, -1]``) is what the sensors read now. A delay of up to ``history`` steps is served.

    Args:
      policy: the controller of every row.
      nstep: control steps (1 ms each).
      nsim, scene, params, effects, nthread: the engine to build, unless ``engine`` is given.
      initial: each row's start (default: at rest in the ``home`` keyframe).
      reset: False continues ``engine`` from its current state (``initial`` must then be None).
      history: samples kept for the sensor models.
      progress: called with the number of steps done, every 100 steps.

    Returns:
      the true ``Trajectory`` (N, nstep, ...); what the controller saw is ``sensed(trajectory, engine)``.
    """
    e = _engine(engine, nsim, scene, params, effects, nthread)
    _start(e, initial, reset)
    has_sensors = any(row.sensors for row in e.rows)
    rec = Recorder(e, nstep)
    start = Recorder(e, 1)
    start.record(0)
    first = start.trajectory()
    for k in range(nstep):
        if k == 0:
            window = first
        else:
            lo = max(0, k - history)
            window = Trajectory(**{n: v[:, lo:k] for n, v in rec.arrays.items()})
        measured = sensed(window, e) if has_sensors else window
        u = np.asarray(policy(k, measured), dtype=float)
        if u.shape not in ((2,), (e.nsim, 2)) or not np.all(np.isfinite(u)):
            raise ValueError(f"the policy must return finite commands of shape (2,) or ({e.nsim}, 2), got {u!r}")
        e.command[:] = np.clip(u, -1.0, 1.0)
        e.advance()
        rec.record(k)
        if progress is not None and (k + 1) % 100 == 0:
            progress(100)
    return rec.trajectory()
