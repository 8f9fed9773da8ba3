"""``restart``: every row of an engine re-started in mid-motion, for replays that re-start a simulation from an
estimated state (multiple shooting, ``hyq_mj.compare``).

``Engine.reset`` starts from rest: it sets the supply to its steady pressure with the valves closed, the seal
friction at its breakaway level and the foot's spring at the keyframe's deflection. A state in mid-motion differs in
all three, and each leaves a transient that a replay would read as a model error (measured on an exact restart of
a simulated recording: the angles off by up to 3.6 encoder steps over 0.25 s with the reset's friction and spring,
by 0.04 steps with the three set here). ``restart`` resets and then sets them.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rest import lever_arms
from hyq_mj.hydraulics.friction import dry_friction_level

SPRING_PROBE = 1e-4  # m: the foot spring deflection used to solve its quasi-static deflection (linear spring)


def restart(
    engine: Engine,
    *,
    q: np.ndarray,
    dq: np.ndarray,
    pressures: np.ndarray,
    spool: np.ndarray,
    spool_velocity: np.ndarray,
    supply_pressure: np.ndarray | None = None,
) -> None:
    """Reset every row of ``engine`` to a state in mid-motion.

    After ``engine.reset(q, dq, pressures=..., spool=..., spool_velocity=...)`` (which validates every argument):

    - the supply pressure is set to ``supply_pressure`` where given (else the reset's steady pressure);
    - the dry-friction level of each cylinder (static law) is the Stribeck level at its piston speed (lever arm
      times ``dq``) where the step after next reads it, and at the speed one step earlier (``dq`` less one step
      of the state's acceleration) where the next step reads it, instead of the breakaway level of a leg at rest;
    - on the fixed scene, the foot's spring is at its quasi-static deflection under the state's accelerations (the
      deflection at which the spring's own acceleration vanishes), at zero speed.

    Args:
      engine: the engine; every row is re-started.
      q: (N, 2) joint angles, rad; dq: (N, 2) joint velocities, rad/s.
      pressures: (N, 2, 2) chamber pressures [joint, A/B], Pa absolute.
      spool: (N, 2) spool positions, normalised; spool_velocity: (N, 2), 1/s.
      supply_pressure: (N,) Pa absolute, or None.
    """
    engine.reset(q, dq, pressures=pressures, spool=spool, spool_velocity=spool_velocity)
    if supply_pressure is not None:
        ps = np.broadcast_to(np.asarray(supply_pressure, dtype=float), (engine.nsim,))
        if not np.all(np.isfinite(ps) & (ps > 0) & (ps <= 1e8)):
            raise ValueError(f"supply_pressure must be absolute pressures in (0, 1e8] Pa, got {supply_pressure!r}")
        engine.state[:, L.PS] = ps
    index = engine.index
    fixed = index.slider_qpos < 0
    spring_q = engine.model.jnt_qposadr[index.foot_spring]
    spring_v = engine.model.jnt_dofadr[index.foot_spring]
    for i, row in enumerate(engine.rows):
        model = engine._row_models[i]
        data = engine.data if engine.batch is None else engine._scratch[id(model)]
        data.qpos[:] = engine._qpos[i]
        data.qvel[:] = engine._qvel[i]
        data.ctrl[:] = engine._ctrl[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_tendon(model, data)
        lever = lever_arms(model, data, index)
        now = _levels(row, np.abs(lever * engine.dq[i]))
        saved = model.tendon_frictionloss[index.tendon].copy()
        model.tendon_frictionloss[index.tendon] = now
        if fixed:
            data.qvel[spring_v] = 0.0
            acc = []
            for deflection in (0.0, SPRING_PROBE):
                data.qpos[spring_q] = deflection
                mujoco.mj_forward(model, data)
                acc.append(data.qacc[spring_v])
            slope = (acc[1] - acc[0]) / SPRING_PROBE
            lo, hi = model.jnt_range[index.foot_spring]
            data.qpos[spring_q] = np.clip(-acc[0] / slope, lo, hi) if slope < 0 else 0.0
        mujoco.mj_forward(model, data)
        # the level the next step's constraint uses came from the speed one step earlier
        before = _levels(row, np.abs(lever * (engine.dq[i] - engine.timestep * data.qacc[index.dof])))
        if engine.batch is None:
            model.tendon_frictionloss[index.tendon] = before
            mujoco.mj_forward(model, data)
            model.tendon_frictionloss[index.tendon] = now
        else:
            model.tendon_frictionloss[index.tendon] = saved
            engine._qpos[i], engine._qvel[i] = data.qpos, data.qvel
            engine._friction[i, : len(index.tendon)] = before
            engine._pending_friction[i] = now


def _levels(row: object, speed: np.ndarray) -> np.ndarray:
    """(2,) the dry-friction levels of a row's cylinders at piston speeds ``speed`` (2,) m/s: the Stribeck
    level under the static law, 0 under a dynamic law (whose force the kernel computes)."""
    out = np.empty(2)
    for j in range(2):
        o = j * L.JOINT_PARAMS
        out[j] = 0.0 if row.packed[o + L.FRICTION_LAW] else dry_friction_level(
            speed[j], row.packed[o + L.F_COULOMB], row.packed[o + L.F_STATIC], row.packed[o + L.V_STRIBECK])
    return out
