"""The linear model of the paper's §4.1: the leg and its hydraulics linearised about an operating point.

States per joint j (hip 0, knee 1): spool position z_j and rate, chamber pressures p_A,j and p_B,j (deviations, Pa),
and, shared, the joint angles q and rates (deviations, rad, rad/s). The input is the *compensated* command c_j: with
the overlap cancelled by the inverse dead band (``hyq_mj.control.deadband``) the valve behaves as a critically
lapped one whose opening is c_j, which is the plant a PID tuned on this model sees.

- Spool: z'' = ω² (c - z) - 2 ζ ω z' (35 Hz, the simulator's spool).
- Chambers (eq. 8-11 linearised): p_A' = β/V_A (K_qA z - (K_cA + C_cp) p_A + C_cp p_B - A_1 L q'), and
  p_B' = β/V_B (-K_qB z - (K_cB + C_cp) p_B + C_cp p_A + A_2 L q'), with the flow gain K_q and the flow-pressure
  coefficient K_c of eq. 8-9 at the operating point's valve opening c_0:

  - ``opening=0`` (the leg at rest, the valve closed): K_q averaged over the two metering edges a chamber sees
    (P->A for c > 0, A->T for c < 0), K_c the valve's leakage alone: a closed, overlapped valve adds almost no
    damping, which is the paper's undamped model;
  - ``opening=c_0 != 0`` (Merritt's operating point of a valve): the leg passes ``q`` at the steady speed that
    opening gives against gravity and the viscous friction, K_q and K_c are those of the two edges open in that
    direction, K_c = -dQ/dp of eq. 8-9 at the flowing pressure drops. K_c grows with the opening and damps the
    oil column: this is where the flow-pressure coefficient matters.
- Leg: M q'' = L (A_1 p_A - A_2 p_B) - K q - D q', with the mass matrix M and the gravity stiffness from MuJoCo at the
  operating point, the stiffness of the preloaded cylinders through their changing lever arms, and the viscous seal
  friction D = B L² (Table 1's 500 N·s/m; zero for the paper's first, undamped form).
"""

from __future__ import annotations

import dataclasses
import math

import control
import mujoco
import numpy as np
import scipy.optimize

from hyq_mj import _validate
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.hydraulics.valve import orifice_flow, valve_flows
from hyq_mj.engine.simulator import Simulator

STATE_NAMES = (
    "z_hip", "dz_hip", "z_knee", "dz_knee", "pA_hip", "pB_hip", "pA_knee", "pB_knee",
    "q_hip", "q_knee", "dq_hip", "dq_knee",
)


@dataclasses.dataclass(frozen=True)
class OperatingPoint:
    """The leg at ``q``, at rest or passing at a steady speed, its pressures holding it against gravity and the
    viscous friction. SI units; arrays per joint (hip, knee).

    Attributes:
      q: (2,) joint angles, rad (model convention).
      opening: (2,) compensated valve openings c_0 (normalised, signed; 0 = closed, at rest).
      piston_velocity: (2,) m/s, positive extending (zero at rest).
      pressures: (2, 2) chamber pressures [joint, A/B], Pa absolute.
      supply_pressure: Pa absolute.
      lever_arm: (2,) dc/dq, m/rad.
      lever_arm_slope: (2,) d²c/dq², m/rad².
      force: (2,) cylinder forces holding the leg, N.
      mass_matrix: (2, 2) joint-space inertia, kg·m² (cylinder moving masses included).
      gravity_stiffness: (2, 2) d(bias torque)/dq, N·m/rad.
      joint_damping: (2,) N·m·s/rad of the joint bearings.
      volumes: (2, 2) chamber volumes [joint, A/B], m³.
      flow_gain: (2, 2) K_q [joint, A/B], m³/s per unit opening.
      flow_pressure: (2, 2) K_c [joint, A/B], m³/(s·Pa).
    """

    q: np.ndarray
    opening: np.ndarray
    piston_velocity: np.ndarray
    pressures: np.ndarray
    supply_pressure: float
    lever_arm: np.ndarray
    lever_arm_slope: np.ndarray
    force: np.ndarray
    mass_matrix: np.ndarray
    gravity_stiffness: np.ndarray
    joint_damping: np.ndarray
    volumes: np.ndarray
    flow_gain: np.ndarray
    flow_pressure: np.ndarray


def operating_point(q: np.ndarray, *, opening: float | tuple[float, float] = 0.0, direction: int = 0,
                    params: HydraulicParams | None = None, scene: str = "fixed") -> OperatingPoint:
    """The operating point of the leg at ``q`` (rad), read from MuJoCo and the hydraulic parameters.

    Args:
      q: (2,) joint angles, rad (model convention).
      opening: compensated valve opening c_0 per joint (a number for both, or (hip, knee)), normalised and signed,
        |c_0| <= 1. Zero puts the leg at rest with the valve closed; otherwise the pressures and the piston speed
        are those of the leg passing ``q`` steadily with the valve open by c_0 (quasi-static: the inertial forces of
        that speed are left out).
      direction: for a joint at rest (c_0 = 0), which metering edges give the flow gain: 0 averages the two
        directions, +1 (-1) takes the edges a positive (negative) command opens, for a small step that way. At rest
        the pressure level is the holding one, which an opening only changes slowly (through K_c).
    """
    if isinstance(direction, (bool, np.bool_)) or direction not in (-1, 0, 1):
        raise ValueError(f"direction must be -1, 0 or +1, got {direction!r}")
    c0 = np.asarray(_validate.pair(np.broadcast_to(np.asarray(opening, dtype=float), (2,)) if np.ndim(opening) == 0
                                   else opening, "opening", "normalised valve opening"))
    if np.any(np.abs(c0) > 1.0):
        raise ValueError(f"opening must be within [-1, 1] (the valve's nominal opening), got {opening!r}")
    sim = Simulator(scene, params)
    sim.reset(q)
    p = sim.params
    m, d, idx = sim.model, sim.data, sim.index
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    mass = full[np.ix_(idx.dof, idx.dof)]
    arm0 = sim.lever_arm
    stiffness = np.zeros((2, 2))
    slope = np.zeros(2)
    h = 1e-6
    for j in range(2):
        torques, arms = [], []
        for sign in (1.0, -1.0):
            d.qpos[idx.qpos[j]] = q[j] + sign * h
            mujoco.mj_forward(m, d)
            torques.append(d.qfrc_bias[idx.dof].copy())
            arms.append(sim.lever_arm[j])
        d.qpos[idx.qpos[j]] = q[j]
        stiffness[:, j] = (torques[0] - torques[1]) / (2 * h)
        slope[j] = (arms[0] - arms[1]) / (2 * h)
    mujoco.mj_forward(m, d)
    p_s, p_t = sim.supply_pressure, p.fluid.tank_pressure
    joint_damping = m.dof_damping[idx.dof].copy()
    pressures, velocity = sim.pressures.copy(), np.zeros(2)
    force = sim.hydraulic_force.copy()
    flow_gain = np.empty((2, 2))
    flow_pressure = np.array([[2.0 * v.leakage_conductance] * 2 for v in p.valves])
    for j in range(2):
        kv = p.valves[j].flow_coefficient
        if c0[j] == 0.0:  # closed: leakage only; the gains of one direction's edges, or both averaged
            pa, pb = pressures[j]
            positive = np.array([_edge(kv, 1.0, p_s - pa, p, j)[0], _edge(kv, 1.0, pb - p_t, p, j)[0]])
            negative = np.array([_edge(kv, 1.0, pa - p_t, p, j)[0], _edge(kv, 1.0, p_s - pb, p, j)[0]])
            flow_gain[j] = {1: positive, -1: negative, 0: 0.5 * (positive + negative)}[direction]
            continue
        damping = p.frictions[j].viscous + joint_damping[j] / arm0[j] ** 2  # N·s/m at the piston
        pressures[j], velocity[j] = _flowing(c0[j], pressures[j], force[j], damping, p_s, p, j)
        force[j] += damping * velocity[j]
        pa, pb = pressures[j]
        drop_a, drop_b = _drops(c0[j], pa, pb, p_s, p_t)
        a = abs(c0[j])
        (q_a, g_a), (q_b, g_b) = _edge(kv, a, drop_a, p, j), _edge(kv, a, drop_b, p, j)
        flow_gain[j] = (q_a / a, q_b / a)
        flow_pressure[j] += (g_a, g_b)
    volumes = np.array([c.chamber_volumes(x) for c, x in zip(p.cylinders, sim.piston_position)])
    return OperatingPoint(
        q=np.asarray(q, dtype=float).copy(),
        opening=c0,
        piston_velocity=velocity,
        pressures=pressures,
        supply_pressure=p_s,
        lever_arm=arm0,
        lever_arm_slope=slope,
        force=force,
        mass_matrix=mass,
        gravity_stiffness=stiffness,
        joint_damping=joint_damping,
        volumes=volumes,
        flow_gain=flow_gain,
        flow_pressure=flow_pressure,
    )


def _edge(kv: float, opening: float, dp: float, p: HydraulicParams, joint: int) -> tuple[float, float]:
    """Flow (m³/s) through one metering edge open by ``opening`` and its derivative in the pressure drop (m³/(s·Pa))."""
    return orifice_flow(kv, opening, dp, p.valves[joint].transition_pressure)


def _drops(c0: float, pa: float, pb: float, p_s: float, p_t: float) -> tuple[float, float]:
    """Pressure drops (Pa) over the metering edges that chambers A and B see with the valve open by ``c0``: P->A and
    B->T for c0 > 0, A->T and P->B for c0 < 0."""
    return (p_s - pa, pb - p_t) if c0 > 0 else (pa - p_t, p_s - pb)


def _flowing(c0: float, rest: np.ndarray, holding: float, damping: float, p_s: float,
             p: HydraulicParams, joint: int) -> tuple[np.ndarray, float]:
    """Chamber pressures (2,) Pa and piston speed m/s of a cylinder moving steadily with the valve open by ``c0``:
    the flows of eq. 8-9 (with leakage) equal the swept ones, and the force equals ``holding + damping · v``."""
    cyl, valve, p_t = p.cylinders[joint], p.valves[joint], p.fluid.tank_pressure
    kv, a1, a2, g, c_cp = valve.flow_coefficient, cyl.piston_area, cyl.ring_area, valve.leakage_conductance, \
        cyl.cross_leakage
    a = abs(c0)

    flow = a * kv * math.sqrt(p_s)  # m³/s: the scale of the flows
    speed = flow / a1  # m/s: the scale of the piston speed

    def residual(x: np.ndarray) -> np.ndarray:
        pa, pb, v = x[0] * 1e6, x[1] * 1e6, x[2] * speed
        # c0 > 0 opens P->A and B->T, c0 < 0 P->B and A->T: the kernel's valve law (hydraulics.valve.valve_flows)
        q_pa, q_at, q_pb, q_bt = valve_flows(kv, g, valve.transition_pressure, a if c0 > 0 else 0.0,
                                             a if c0 < 0 else 0.0, p_s, pa, pb, p_t)[:4]
        qa = q_pa - q_at - c_cp * (pa - pb)
        qb = q_pb - q_bt + c_cp * (pa - pb)
        return np.array([(qa - a1 * v) / flow, (qb + a2 * v) / flow,
                         (cyl.force(pa, pb, p_t) - holding - damping * v) / (a1 * 1e5)])

    guess = np.array([rest[0] * 1e-6, rest[1] * 1e-6, math.copysign(0.5, c0)])
    solution, _, _, message = scipy.optimize.fsolve(residual, guess, full_output=True, xtol=1e-12)
    pa, pb = solution[0] * 1e6, solution[1] * 1e6
    if np.max(np.abs(residual(solution))) > 1e-9 or not (p_t < min(pa, pb) and max(pa, pb) < p_s):
        raise ValueError(f"no steady flow through the valve at opening {c0!r} against a load of {holding:.1f} N "
                         f"({message.strip()}): the supply cannot move this load that way")
    return np.array([pa, pb]), float(solution[2] * speed)


def state_space(op: OperatingPoint, *, params: HydraulicParams | None = None, viscous: bool = True) -> control.StateSpace:
    """The MIMO model: inputs (c_hip, c_knee), outputs (q_hip, q_knee) in rad; states ``STATE_NAMES``.

    ``viscous=False`` drops the seal's viscous friction: the paper's first, undamped form (§4.1).
    """
    p = params or HydraulicParams()
    beta = p.fluid.bulk_modulus
    a = np.zeros((12, 12))
    b = np.zeros((12, 2))
    for j in range(2):
        z, dz, pa, pb, q, dq = 2 * j, 2 * j + 1, 4 + 2 * j, 5 + 2 * j, 8 + j, 10 + j
        a1, a2, c_cp = p.cylinders[j].piston_area, p.cylinders[j].ring_area, p.cylinders[j].cross_leakage
        w, zeta = 2 * math.pi * p.valves[j].spool_frequency, p.valves[j].spool_damping
        a[z, dz] = 1.0
        a[dz, z], a[dz, dz], b[dz, j] = -w * w, -2 * zeta * w, w * w
        ca, cb = beta / op.volumes[j, 0], beta / op.volumes[j, 1]
        kqa, kqb = op.flow_gain[j]
        kca, kcb = op.flow_pressure[j]
        arm = op.lever_arm[j]
        a[pa, z], a[pa, pa], a[pa, pb], a[pa, dq] = ca * kqa, -ca * (kca + c_cp), ca * c_cp, -ca * a1 * arm
        a[pb, z], a[pb, pb], a[pb, pa], a[pb, dq] = -cb * kqb, -cb * (kcb + c_cp), cb * c_cp, cb * a2 * arm
        a[q, dq] = 1.0
    m_inv = np.linalg.inv(op.mass_matrix)
    torque_p = np.zeros((2, 4))  # torque per pressure deviation
    for j in range(2):
        torque_p[j, 2 * j] = op.lever_arm[j] * p.cylinders[j].piston_area
        torque_p[j, 2 * j + 1] = -op.lever_arm[j] * p.cylinders[j].ring_area
    stiffness = op.gravity_stiffness - np.diag(op.lever_arm_slope * op.force)
    seal = np.array([f.viscous for f in p.frictions]) if viscous else 0.0
    damping = np.diag(seal * op.lever_arm**2 + op.joint_damping)
    a[10:12, 4:8] = m_inv @ torque_p
    a[10:12, 8:10] = -m_inv @ stiffness
    a[10:12, 10:12] = -m_inv @ damping
    c = np.zeros((2, 12))
    c[0, 8], c[1, 9] = 1.0, 1.0
    return control.ss(a, b, c, np.zeros((2, 2)), states=list(STATE_NAMES), inputs=["c_hip", "c_knee"],
                      outputs=["q_hip", "q_knee"])


def siso(op: OperatingPoint, joint: int, *, params: HydraulicParams | None = None, viscous: bool = True,
         valve: control.TransferFunction | None = None) -> control.TransferFunction:
    """Angle of ``joint`` over its compensated command, the other joint held still (the paper's decoupled SISO
    model).

    With ``valve=None`` the valve is the simulator's spool: a 6th-order transfer function (spool 2, chambers 2,
    joint 2). ``valve`` replaces the spool by another model of the opening over the command with unit DC gain, such
    as the third-order lag fitted on the valve bench (``hyq_mj.design.valve_bench.FrequencyResponse.transfer_function``),
    which is how the paper built its linear model (§5, Fig. 4): a 7th-order transfer function.
    """
    if joint not in (0, 1):
        raise ValueError(f"joint must be 0 (hip) or 1 (knee), got {joint!r}")
    if valve is not None:
        if not (isinstance(valve, control.TransferFunction) and valve.ninputs == valve.noutputs == 1
                and valve.isctime() and abs(float(np.real(valve.dcgain())) - 1.0) < 1e-6):
            raise ValueError("valve must be a continuous SISO python-control TransferFunction with unit DC gain "
                             f"(normalised opening over command), got {valve!r}")
    # the other joint held still: drop the leg's inertial and stiffness coupling, then keep this joint's states
    alone = dataclasses.replace(op, mass_matrix=np.diag(np.diag(op.mass_matrix)),
                                gravity_stiffness=np.diag(np.diag(op.gravity_stiffness)))
    full = state_space(alone, params=params, viscous=viscous)
    if valve is None:
        keep = [2 * joint, 2 * joint + 1, 4 + 2 * joint, 5 + 2 * joint, 8 + joint, 10 + joint]
        sub = control.ss(full.A[np.ix_(keep, keep)], full.B[keep, joint : joint + 1], np.eye(6)[4:5], np.zeros((1, 1)))
        return control.ss2tf(sub)
    # chambers and joint driven by the opening z itself, after the given valve model
    keep = [4 + 2 * joint, 5 + 2 * joint, 8 + joint, 10 + joint]
    hydraulic = control.ss(full.A[np.ix_(keep, keep)], full.A[keep, 2 * joint : 2 * joint + 1], np.eye(4)[2:3],
                           np.zeros((1, 1)))
    return control.ss2tf(hydraulic * control.ss(valve))
