"""The state a reset starts from: the leg posed, and the hydraulics that hold it still against gravity."""

from __future__ import annotations

import mujoco
import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.hydraulics.supply import relief_flow
from hyq_mj.leg.scenes import LegIndex


def rest_state(model: mujoco.MjModel, data: mujoco.MjData, index: LegIndex, params: HydraulicParams, *,
               q: np.ndarray | None, dq: np.ndarray | None, pressures: np.ndarray | None,
               spool: np.ndarray | None, spool_velocity: np.ndarray | None) -> np.ndarray:
    """Pose ``data`` (keyframe ``home``, then ``q`` rad and ``dq`` rad/s) and return the hydraulic state row.

    On the slider the foot spring carries the whole weight and the foot sits on the floor. The forces of the
    state are written to ``data.ctrl``; ``data`` is left with the kinematics of the state (``mj_forward``), as
    ``mj_step1`` would leave it, so the next step starts at ``mj_step2``. Inputs are validated by the caller.

    Returns:
      (STATE_SIZE,) the state: supply at its steady pressure with the valves closed, chambers at ``pressures``
      ([joint, A/B] Pa absolute) or at the pressures that hold the leg nearest to mid-supply pressure.
    """
    mujoco.mj_resetDataKeyframe(model, data, 0)
    if q is not None:
        data.qpos[index.qpos] = q
    if dq is not None:
        data.qvel[index.dof] = dq
    mujoco.mj_forward(model, data)
    if index.slider_qpos >= 0:
        weight = mujoco.mj_getTotalmass(model) * -model.opt.gravity[2]
        data.qpos[model.jnt_qposadr[index.foot_spring]] = weight / model.jnt_stiffness[index.foot_spring]
        mujoco.mj_forward(model, data)
        data.qpos[index.slider_qpos] -= data.geom_xpos[index.foot_geom, 2] - model.geom_size[index.foot_geom, 0]
        mujoco.mj_forward(model, data)
    s = np.zeros(L.STATE_SIZE)
    s[L.PS] = steady_supply_pressure(params)
    if pressures is None:
        pressures = holding_pressures(model, data, index, params, s[L.PS])
    p_t = params.fluid.tank_pressure
    for j, cyl in enumerate(params.cylinders):
        o = j * L.JOINT_STATE
        s[o + L.PA], s[o + L.PB] = pressures[j]
        s[o + L.LENGTH] = data.ten_length[index.tendon[j]]
        s[o + L.FORCE] = cyl.force(*pressures[j], p_t)
        if spool is not None:
            s[o + L.Z] = spool[j]
        if spool_velocity is not None:
            s[o + L.ZD] = spool_velocity[j]
        data.ctrl[index.actuator[j]] = s[o + L.FORCE]
    return s


def steady_supply_pressure(params: HydraulicParams) -> float:
    """Supply pressure (Pa) with both valves centred: pump flow = relief flow + the valves' leakage (Newton)."""
    sup, p_t = params.supply, params.fluid.tank_pressure
    # each valve leaks P->A->T and P->B->T: two series pairs of conductance g, i.e. g per valve
    g = sum(v.leakage_conductance for v in params.valves)
    p = sup.cracking_pressure + sup.override * sup.pump_flow
    for _ in range(50):
        q, dq = relief_flow(p, sup.cracking_pressure, sup.override, sup.relief_transition)
        step = (sup.pump_flow - q - g * (p - p_t)) / (dq + g)
        p += step
        if abs(step) < 1e-6:
            break
    return p


def gravity_forces(model: mujoco.MjModel, data: mujoco.MjData, index: LegIndex) -> np.ndarray:
    """Cylinder forces (2,), N, that hold the leg still at the state in ``data``.

    On the table they balance the joints' bias forces; on the slider the foot also carries the whole weight on
    the floor, whose reaction acts on the joints through the foot's Jacobian.
    """
    torque = data.qfrc_bias.copy()
    if index.slider_qpos >= 0:
        jac = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jac, None, index.foot_site)
        torque -= jac[2] * mujoco.mj_getTotalmass(model) * -model.opt.gravity[2]
    return torque[index.dof] / lever_arms(model, data, index)


def moment_indices(model: mujoco.MjModel, index: LegIndex) -> np.ndarray:
    """(2,) where each cylinder's lever arm about its joint sits in MuJoCo's sparse tendon Jacobian ``ten_J``."""
    out = np.empty(2, dtype=int)
    for j, (t, dof) in enumerate(zip(index.tendon, index.dof)):
        adr, nnz = model.ten_J_rowadr[t], model.ten_J_rownnz[t]
        out[j] = adr + list(model.ten_J_colind[adr : adr + nnz]).index(dof)
    return out


def lever_arms(model: mujoco.MjModel, data: mujoco.MjData, index: LegIndex) -> np.ndarray:
    """(2,) signed lever arms dc/dq of the cylinders about their joints, m/rad (MuJoCo's tendon Jacobian)."""
    return data.ten_J[moment_indices(model, index)].copy()


def holding_pressures(model: mujoco.MjModel, data: mujoco.MjData, index: LegIndex, params: HydraulicParams,
                      p_s: float) -> np.ndarray:
    """(2, 2) chamber pressures [joint, A/B], Pa, whose force holds the leg, nearest to mid-supply pressure."""
    p_t = params.fluid.tank_pressure
    mid = 0.5 * (p_s + p_t)
    out = np.empty((2, 2))
    for j, force in enumerate(gravity_forces(model, data, index)):
        a1, a2 = params.cylinders[j].piston_area, params.cylinders[j].ring_area
        # (pa - p_t) a1 - (pb - p_t) a2 = force with pa = mid + l a1, pb = mid - l a2
        lam = (force - (mid - p_t) * (a1 - a2)) / (a1 * a1 + a2 * a2)
        out[j] = np.clip([mid + lam * a1, mid - lam * a2], params.fluid.vapour_pressure, p_s)
    return out
