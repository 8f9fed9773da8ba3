"""The compiled hydraulic step: valve spools, chamber pressures and the shared supply over one MuJoCo step.

Coupling with MuJoCo (see ``hyq_mj.engine.simulator``): MuJoCo's semi-implicit Euler step moves the joints from q_n to
q_{n+1} under the hydraulic force F_n. This kernel then integrates the hydraulics over the same interval, with the
piston displacement taken from MuJoCo's own cylinder (tendon) lengths at both ends, so the oil sees exactly the motion
the mechanics made, and returns F_{n+1} for the next step. In the staggered (leapfrog) reading of semi-implicit Euler
the force at t_n drives the velocity from t_{n-1/2} to t_{n+1/2}, which is centred: the oil-column stiffness gets no
artificial energy gain from a piston velocity frozen at the start of the step. (The whole scheme still converges at
first order in the step, measured: implicit damping, friction levels and the valve's kinks are first order.)

Inside the interval, each hydraulic sub-step:
- advances the spool exactly (zero-order hold of the command; the spool is linear),
- evaluates the metering-edge openings at the sub-step's mean spool position,
- integrates the five pressures (two chambers per joint and the supply) with a linearly implicit (Rosenbrock)
  Euler step: ``(I - dt·J) Δp = dt·f(p)``, where J is the exact Jacobian of the orifice, leakage and relief flows.
  This is L-stable, so the stiff laminar region of the orifices and tiny blocked volumes cannot make it blow up,
- keeps every pressure at or above the vapour pressure (cavitation is clamped; mass is not conserved while it is).

In a row with air the pressures take ``AIR_SUBSTEPS`` such steps per sub-step (the spool and the openings one), since
the air's bulk modulus is held at each step's starting pressure.

The pressure update is a discrete mass balance: for each chamber ``V_mid/β·Δp = dt·Q_in - ΔV`` holds to round-off,
with ``Q_in`` the linearised flow at the end of the sub-step, which is what the kernel accumulates as the inflow
volume.
"""

from __future__ import annotations

import numpy as np

from hyq_mj._jit import jit
from hyq_mj.engine import layout as L
from hyq_mj.hydraulics.cylinder import chamber_volumes, force
from hyq_mj.hydraulics.fluid import entrained_air_bulk_modulus, released_air_bulk_modulus
from hyq_mj.hydraulics.friction import dry_friction_level, lugre_step
from hyq_mj.hydraulics.supply import relief_flow
from hyq_mj.hydraulics.valve import openings, orifice_flow, valve_flows


AIR_SUBSTEPS = 10
"""Pressure steps per hydraulic sub-step in a row with air (``AIR_FRACTION > 0`` at either joint). Near tank
pressure the air's bulk modulus changes by orders of magnitude within a 1 ms step, and one held at the step's
starting pressure is far off: measured on a chirp whose chambers cavitate, with 1.5 % air that dissolves above 5 bar
(blind seed 2046, 0.1 ms truth), the true model at the 1 ms step with one pressure step a sub-step left 12 times the
nominal model's held-out residual; with ten, a twentieth of it. The spool and the openings are still updated once a
sub-step; only the pressures take the smaller steps."""


@jit
def hydraulic_step(
    state: np.ndarray,
    params: np.ndarray,
    command: np.ndarray,
    length: np.ndarray,
    h: float,
    n_sub: int,
    force_out: np.ndarray,
    friction_out: np.ndarray,
    warnings: np.ndarray,
) -> int:
    """Advance the hydraulics of N simulations over one MuJoCo step of ``h`` seconds, in place.

    Args:
      state: (N, STATE_SIZE) hydraulic states (``layout``), updated.
      params: (N, PARAM_SIZE) packed parameters; the spool transition must be for ``h / n_sub``.
      command: (N, 2) valve commands in [-1, 1] (already saturated), held over the step.
      length: (N, 2) cylinder (tendon) lengths at the end of the step, m.
      h: the MuJoCo step, s.
      n_sub: hydraulic sub-steps per MuJoCo step.
      force_out: (N, 2) written with the hydraulic force of each cylinder at the new state, N.
      warnings: (N, k) MuJoCo's warning counters of each simulation after its step (``MjData.warning.number``).
      friction_out: (N, 2) written with the dry-friction level for the next step, N (MuJoCo's frictionloss);
        0 where the row's friction law is dynamic (LuGre), whose force is then part of ``force_out``.

    Returns:
      -1, or the first row that has blown up: a MuJoCo warning, a non-finite or absurd pressure (above 1 GPa), or
      a piston half a stroke or more beyond its ends. The caller names what (``engine.blowup``).

    The law slots are chosen per row by the effect columns of ``params`` (``layout``): chamber-to-tank leakage
    (``EXT_LEAK_*``, implicit like the valve's own leakage), the bulk modulus (constant, or the entrained-air law of
    ``fluid.entrained_air_bulk_modulus`` where ``AIR_FRACTION > 0``) and the dry friction (``FRICTION_LAW``).
    """
    n = state.shape[0]
    dt = h / n_sub
    status = -1
    work = np.empty((2, 17))  # per joint: the block solve and the flows, reused by the second pass
    acc = np.empty((2, 3))  # per joint: summed inflow A, inflow B, supply draw over the sub-steps
    edges = np.empty((2, 2))  # per joint: the metering edges' openings over the sub-step
    for i in range(n):
        s = state[i]
        p = params[i]
        beta = p[L.BETA]
        p_t = p[L.P_TANK]
        p_vap = p[L.P_VAPOUR]
        c_s = beta / p[L.V_SUPPLY]
        acc[:, :] = 0.0
        sum_rv = 0.0
        reps = 1
        if p[L.AIR_FRACTION] > 0.0 or p[L.JOINT_PARAMS + L.AIR_FRACTION] > 0.0:
            reps = AIR_SUBSTEPS
        dt_r = dt / reps
        weight = 1.0 / reps
        for k in range(n_sub):
            for j in range(2):  # spool: exact update over the sub-step; openings at its mean position
                o = j * L.JOINT_STATE
                q = j * L.JOINT_PARAMS
                z0 = s[o + L.Z]
                zd0 = s[o + L.ZD]
                u = command[i, j]
                z1 = p[q + L.PHI] * z0 + p[q + L.PHI + 1] * zd0 + p[q + L.GAMMA] * u
                s[o + L.ZD] = p[q + L.PHI + 2] * z0 + p[q + L.PHI + 3] * zd0 + p[q + L.GAMMA + 1] * u
                s[o + L.Z] = z1
                edges[j, 0], edges[j, 1] = openings(0.5 * (z0 + z1), p[q + L.OV_POS], p[q + L.OV_NEG])
            for rep in range(reps):
                p_s = s[L.PS]
                q_rv, g_rv = relief_flow(p_s, p[L.P_CRACK], p[L.K_RELIEF], p[L.W_RELIEF])
                r_s = p[L.Q_PUMP] - q_rv
                diag_s = g_rv
                couple_s = 0.0
                for j in range(2):
                    o = j * L.JOINT_STATE
                    q = j * L.JOINT_PARAMS
                    # piston motion over the MuJoCo step, from the tendon lengths at both ends
                    v = (length[i, j] - s[o + L.LENGTH]) / h
                    x_mid = s[o + L.LENGTH] - p[q + L.CLOSED_LENGTH] + v * (k + (rep + 0.5) * weight) * dt
                    a_pos = edges[j, 0]
                    a_neg = edges[j, 1]
                    a1 = p[q + L.AREA_A]
                    a2 = p[q + L.AREA_B]
                    v_a, v_b = chamber_volumes(p[q + L.V0], a1, a2, p[q + L.STROKE], x_mid)
                    air = p[q + L.AIR_FRACTION]
                    if air > 0.0:  # entrained air: the bulk modulus at this step's starting pressures
                        sat = p[q + L.AIR_SATURATION]
                        if sat > 0.0:  # air that dissolves above the saturation pressure
                            c_a = released_air_bulk_modulus(s[o + L.PA], beta, air, p[q + L.AIR_INDEX], p_t,
                                                            sat) / v_a
                            c_b = released_air_bulk_modulus(s[o + L.PB], beta, air, p[q + L.AIR_INDEX], p_t,
                                                            sat) / v_b
                        else:
                            c_a = entrained_air_bulk_modulus(s[o + L.PA], beta, air, p[q + L.AIR_INDEX], p_t) / v_a
                            c_b = entrained_air_bulk_modulus(s[o + L.PB], beta, air, p[q + L.AIR_INDEX], p_t) / v_b
                    else:
                        c_a = beta / v_a
                        c_b = beta / v_b
                    # metering edges: turbulent orifice plus laminar leakage
                    pa = s[o + L.PA]
                    pb = s[o + L.PB]
                    kv = p[q + L.KV]
                    dpt = p[q + L.DP_T]
                    leak = p[q + L.LEAK]
                    c_cp = p[q + L.CROSS_LEAK]
                    ge_a = -p[q + L.EXT_LEAK_A]  # chamber-to-tank leakage and its (stabilising) pressure derivative
                    ge_b = -p[q + L.EXT_LEAK_B]
                    qe_a = ge_a * (pa - p_t)
                    qe_b = ge_b * (pb - p_t)
                    if p[q + L.EXT_ORIFICE_A] > 0.0 or p[q + L.EXT_ORIFICE_B] > 0.0:  # a turbulent leak to tank
                        q_t, g_t = orifice_flow(p[q + L.EXT_ORIFICE_A], 1.0, pa - p_t, dpt)
                        qe_a -= q_t
                        ge_a -= g_t
                        q_t, g_t = orifice_flow(p[q + L.EXT_ORIFICE_B], 1.0, pb - p_t, dpt)
                        qe_b -= q_t
                        ge_b -= g_t
                    wk = work[j]
                    wk[4], wk[5], wk[6], wk[7], wk[8], wk[9], wk[10], wk[11] = valve_flows(
                        kv, leak, dpt, a_pos, a_neg, p_s, pa, pb, p_t)
                    wk[12] = c_cp * (pa - pb)
                    wk[13] = qe_a
                    wk[14] = qe_b
                    wk[15] = ge_a
                    wk[16] = ge_b
                    # (I - dt J) block for (dA, dB), right-hand side, and the column that couples to dP_S
                    m11 = 1.0 + dt_r * c_a * (wk[8] + wk[9] + c_cp - ge_a)
                    m12 = -dt_r * c_a * c_cp
                    m21 = -dt_r * c_b * c_cp
                    m22 = 1.0 + dt_r * c_b * (wk[10] + wk[11] + c_cp - ge_b)
                    r_a = dt_r * c_a * (wk[4] - wk[5] - wk[12] + qe_a - a1 * v)
                    r_b = dt_r * c_b * (wk[6] - wk[7] + wk[12] + qe_b + a2 * v)
                    w_a = dt_r * c_a * wk[8]
                    w_b = dt_r * c_b * wk[10]
                    det = m11 * m22 - m12 * m21
                    wk[0] = (m22 * r_a - m12 * r_b) / det
                    wk[1] = (m11 * r_b - m21 * r_a) / det
                    wk[2] = (m22 * w_a - m12 * w_b) / det
                    wk[3] = (m11 * w_b - m21 * w_a) / det
                    r_s -= wk[4] + wk[6]
                    diag_s += wk[8] * (1.0 - wk[2]) + wk[10] * (1.0 - wk[3])
                    couple_s += wk[8] * wk[0] + wk[10] * wk[1]
                d_s = dt_r * c_s * (r_s + couple_s) / (1.0 + dt_r * c_s * diag_s)
                for j in range(2):
                    o = j * L.JOINT_STATE
                    q = j * L.JOINT_PARAMS
                    wk = work[j]
                    d_a = wk[0] + wk[2] * d_s
                    d_b = wk[1] + wk[3] * d_s
                    # linearised flows at the end of the step: exactly the flows the pressure update integrates
                    q_pa = wk[4] + wk[8] * (d_s - d_a)
                    q_at = wk[5] + wk[9] * d_a
                    q_pb = wk[6] + wk[10] * (d_s - d_b)
                    q_bt = wk[7] + wk[11] * d_b
                    q_cp = wk[12] + p[q + L.CROSS_LEAK] * (d_a - d_b)
                    q_in_a = q_pa - q_at - q_cp + wk[13] + wk[15] * d_a
                    q_in_b = q_pb - q_bt + q_cp + wk[14] + wk[16] * d_b
                    s[o + L.PA] = max(s[o + L.PA] + d_a, p_vap)
                    s[o + L.PB] = max(s[o + L.PB] + d_b, p_vap)
                    s[o + L.VOLUME_A] += q_in_a * dt_r
                    s[o + L.VOLUME_B] += q_in_b * dt_r
                    acc[j, 0] += q_in_a * weight
                    acc[j, 1] += q_in_b * weight
                    acc[j, 2] += (q_pa + q_pb) * weight
                sum_rv += (q_rv + g_rv * d_s) * weight
                s[L.PS] = max(s[L.PS] + d_s, p_vap)
        # end of the step: mean flows, new force, friction level for the next step
        inv = 1.0 / n_sub
        s[L.RELIEF_FLOW] = sum_rv * inv
        for j in range(2):
            o = j * L.JOINT_STATE
            q = j * L.JOINT_PARAMS
            v = (length[i, j] - s[o + L.LENGTH]) / h
            s[o + L.FLOW_A] = acc[j, 0] * inv
            s[o + L.FLOW_B] = acc[j, 1] * inv
            s[o + L.SUPPLY_FLOW] = acc[j, 2] * inv
            s[o + L.LENGTH] = length[i, j]
            s[o + L.VELOCITY] = v
            f = force(s[o + L.PA], s[o + L.PB], p_t, p[q + L.AREA_A], p[q + L.AREA_B])
            s[o + L.FORCE] = f
            if p[q + L.FRICTION_LAW] == 0.0:
                force_out[i, j] = f
                friction_out[i, j] = dry_friction_level(
                    abs(v), p[q + L.F_COULOMB], p[q + L.F_STATIC], p[q + L.V_STRIBECK]
                )
            else:  # LuGre: the bristle state over the step's piston motion; its force acts with the pressures'
                z1, f_dry = lugre_step(s[o + L.BRISTLE], v, h, p[q + L.LUGRE_SIGMA0], p[q + L.LUGRE_SIGMA1],
                                       p[q + L.F_COULOMB], p[q + L.F_STATIC], p[q + L.V_STRIBECK])
                s[o + L.BRISTLE] = z1
                s[o + L.DRY_FRICTION] = f_dry
                force_out[i, j] = f - f_dry
                friction_out[i, j] = 0.0
            x = length[i, j] - p[q + L.CLOSED_LENGTH]
            stroke = p[q + L.STROKE]
            if not (abs(f) < 1e9 and -0.5 * stroke < x < 1.5 * stroke and s[o + L.PA] < 1e9 and s[o + L.PB] < 1e9):
                if status < 0:
                    status = i
        for w in range(warnings.shape[1]):
            if warnings[i, w] != 0 and status < 0:
                status = i
        if not s[L.PS] < 1e9 and status < 0:
            status = i
    return status
