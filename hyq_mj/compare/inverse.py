"""MuJoCo's inverse dynamics at a recording's measured motion."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hyq_mj.leg import scenes as leg_model
from hyq_mj.compare.signals import smooth
from hyq_mj.engine.rest import lever_arms
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.recordings.base import Recording


@dataclasses.dataclass(frozen=True)
class Mechanics:
    """A scene compiled for inverse dynamics: the model, a data to work in, the leg's index."""

    model: mujoco.MjModel
    data: mujoco.MjData
    index: leg_model.LegIndex


def inverse_model(scene: str, params: HydraulicParams, payload: float = 0.0) -> Mechanics:
    """The scene with the parameters' viscous friction and moving mass, without the dry friction (which the
    equations treat themselves), and ``payload`` kg at the foot."""
    model, index = leg_model.load(scene)
    t = index.tendon
    model.tendon_damping[t] = [f.viscous for f in params.frictions]
    model.tendon_armature[t] = [c.moving_mass for c in params.cylinders]
    model.tendon_frictionloss[t] = 0.0
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_INVDISCRETE  # consistent with the implicit integrator
    if payload:
        model.body_mass[index.foot_body] += payload
    data = mujoco.MjData(model)
    if payload:
        mujoco.mj_setConst(model, data)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    return Mechanics(model=model, data=data, index=index)


def inverse_dynamics(mechanics: Mechanics, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the cylinders of ``mechanics`` must do for the motion ``q``, ``dq``, ``ddq`` (n, 2) (rad, rad/s,
    rad/s²), in MuJoCo's discrete-time inverse dynamics (``ddq`` is the change of velocity over the next step per
    step, as the scene's implicit integrator makes it).

    Returns:
      (torque, lever, x): (n, 2) joint torques, N·m, that the cylinders must apply (inertia with the moving mass,
      gravity, the viscous seal friction, joint damping and end stops included, the dry friction not; the foot
      spring moving with the shank); the lever arms, m/rad; the piston positions, m (0 = retracted).
    """
    model, data, index = mechanics.model, mechanics.data, mechanics.index
    n = q.shape[0]
    torque, lever, x = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    closed = index.closed_length
    tendon = index.tendon
    for k in range(n):
        data.qpos[index.qpos] = q[k]
        data.qvel[index.dof] = dq[k]
        data.qacc[index.dof] = ddq[k]
        mujoco.mj_inverse(model, data)
        torque[k] = data.qfrc_inverse[index.dof]
        lever[k] = lever_arms(model, data, index)
        x[k] = data.ten_length[tendon] - closed
    return torque, lever, x


def cylinder_forces(recording: Recording, scene: str, params: HydraulicParams) -> np.ndarray:
    """(T, 2) the cylinder forces, N, that the recording's smoothed motion needs (inverse dynamics over the lever
    arm)."""
    q = smooth(recording.q)
    torque, lever, _ = inverse_dynamics(inverse_model(scene, params), q, smooth(recording.q, deriv=1),
                                        smooth(recording.q, deriv=2))
    return torque / lever
