"""Residuals per equation: which law a recording breaks, from the measured signals alone.

Each equation of the model is evaluated on the measured signals in the discrete form the simulator integrates
(``prepare``) and then smoothed (``signals.smooth``); its residual is what the law leaves unexplained:

- ``torque_<joint>`` (N, along the cylinder): the seal friction the motion implies, ``F_hyd - τ/L`` (the hydraulic
  force of eq. 12 from the measured pressures, less MuJoCo's inverse dynamics ``mj_inverse`` at the measured motion
  over the lever arm; inertia, gravity, the viscous friction and end stops included), less the dry friction the
  model allows: its Stribeck level against the motion while sliding, anything within the breakaway force while at
  rest. Mechanics, friction, payload, external loads;
- ``continuity_<joint>_<chamber>`` (m³/s): the valve's flow into the chamber (eq. 8-9, the spool from the command
  history, the measured pressures; the valve's leakage paths, the cross-piston and the modelled chamber-to-tank
  leakage) less the piston's displacement flow ``A·v`` less the compression ``V/β·dp/dt``. Valve, leakage,
  compressibility, and sensor timing (the spool comes from the commands, the rest from the sensors);
- ``supply`` (m³/s, where the supply pressure is measured): the pump's flow less the relief valve's and both
  valves' draw less the line's compression.

A residual is judged against the same equation evaluated on the replay's noise-free prediction (the filter's and
the discretisation's own residual, which the two share) and on that prediction with noise at the noise floor
added (``locate``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.ndimage import minimum_filter1d

from hyq_mj._jit import jit
from hyq_mj.compare.inverse import Mechanics, inverse_dynamics
from hyq_mj.compare.signals import smooth
from hyq_mj.engine import layout as L
from hyq_mj.engine.pack import Row
from hyq_mj.hydraulics.friction import dry_friction_level
from hyq_mj.hydraulics.supply import relief_flow
from hyq_mj.hydraulics.valve import openings, orifice_flow

JOINTS = ("hip", "knee")
CHAMBERS = ("A", "B")
STUCK_SPEED = 0.01  # m/s: a piston slower than this (smoothed) may be held by its seal: any force within breakaway
CAVITATION_MARGIN = 1.0e5  # Pa above the vapour pressure: a chamber below that may be clamped (cavitating)
STUCK_SPAN = 20  # samples: ... and so may one that is that slow this near (the soft friction constraint, the
#                  level set 2 ms late and the smoothing all blur where sticking starts and ends)
TORQUE = tuple(f"torque_{j}" for j in JOINTS)
CONTINUITY = tuple(f"continuity_{j}_{c}" for j in JOINTS for c in CHAMBERS)
SUPPLY = "supply"
UNITS = {**{n: "N" for n in TORQUE}, **{n: "m³/s" for n in CONTINUITY}, SUPPLY: "m³/s"}
LAWS = {**{n: "torque balance (mechanics, friction, payload)" for n in TORQUE},
        **{n: "chamber continuity (valve, leakage, compressibility)" for n in CONTINUITY},
        SUPPLY: "supply balance (pump, relief valve, valves' draw)"}


@dataclasses.dataclass(frozen=True)
class Motion:
    """The signals an equation needs, over n consecutive samples at 1 kHz (SI units).

    Attributes:
      q: (n, 2) joint angles, rad.
      pressures: (n, 2, 2) chamber pressures [joint, A/B], Pa absolute.
      supply: (n,) supply pressure, Pa absolute.
      spool: (n, 2) spool positions (from the command history), normalised.
    """

    q: np.ndarray
    pressures: np.ndarray
    supply: np.ndarray
    spool: np.ndarray

    def part(self, sl: slice) -> "Motion":
        return Motion(q=self.q[sl], pressures=self.pressures[sl], supply=self.supply[sl], spool=self.spool[sl])


@jit
def _flows(z: np.ndarray, p: np.ndarray, ps: np.ndarray, packed: np.ndarray, out: np.ndarray) -> None:
    """Per step k (from sample k-1 to k, k >= 1): the valve's net inflow into each chamber and each valve's
    supply draw, written into ``out`` (n, 2, 3): [inflow A, inflow B, supply draw] per joint, m³/s. As the kernel
    integrates them: the openings at the step's mean spool position, the flows at the step's end pressures, the
    valve's leakage paths, the cross-piston and the chamber-to-tank leakage. Row 0 repeats row 1."""
    p_t = packed[L.P_TANK]
    for k in range(1, z.shape[0]):
        for j in range(2):
            q = j * L.JOINT_PARAMS
            a_pos, a_neg = openings(0.5 * (z[k - 1, j] + z[k, j]), packed[q + L.OV_POS], packed[q + L.OV_NEG])
            kv, dpt, leak = packed[q + L.KV], packed[q + L.DP_T], packed[q + L.LEAK]
            pa, pb = p[k, j, 0], p[k, j, 1]
            q_pa = orifice_flow(kv, a_pos, ps[k] - pa, dpt)[0] + leak * (ps[k] - pa)
            q_at = orifice_flow(kv, a_neg, pa - p_t, dpt)[0] + leak * (pa - p_t)
            q_pb = orifice_flow(kv, a_neg, ps[k] - pb, dpt)[0] + leak * (ps[k] - pb)
            q_bt = orifice_flow(kv, a_pos, pb - p_t, dpt)[0] + leak * (pb - p_t)
            cross = packed[q + L.CROSS_LEAK] * (pa - pb)
            out[k, j, 0] = q_pa - q_at - cross - packed[q + L.EXT_LEAK_A] * (pa - p_t)
            out[k, j, 1] = q_pb - q_bt + cross - packed[q + L.EXT_LEAK_B] * (pb - p_t)
            out[k, j, 2] = q_pa + q_pb
    if z.shape[0] > 1:
        out[0] = out[1]


def _step_difference(x: np.ndarray, dt: float) -> np.ndarray:
    """(n, ...) the change over the step that ends at each sample, per s (row 0 repeats row 1)."""
    out = np.empty_like(x)
    out[1:] = (x[1:] - x[:-1]) / dt
    out[0] = out[1] if x.shape[0] > 1 else 0.0
    return out


@dataclasses.dataclass(frozen=True)
class Prepared:
    """A ``Motion`` in the discrete form the simulator integrates, from which every equation follows.

    Per sample n: the velocity over the step that ends there, ``v_n = (q_n - q_{n-1})/h`` (MuJoCo's semi-implicit
    Euler velocity), the acceleration ``a_n = (v_{n+1} - v_n)/h`` that the force of sample n produced, MuJoCo's
    discrete-time inverse dynamics at (q_n, v_n, a_n), the piston motion and chamber pressure changes over the
    step. The equations are evaluated sample by sample in that form and only then smoothed (``signals.smooth``):
    smoothing the signals first and differentiating after does not commute with the laws (measured: the
    smoothed accelerations of a 25 Hz oil-column ringing came out at half their size, and the torque balance of a
    noise-free simulation off by 50 N).
    """

    motion: Motion
    row: Row
    implied: np.ndarray  # (n, 2) smoothed seal friction the torque balance implies, N along the cylinder
    piston_speed: np.ndarray  # (n, 2) smoothed piston speeds, m/s
    piston_step: np.ndarray  # (n, 2) raw piston speeds over each step, m/s
    x_mid: np.ndarray  # (n, 2) piston positions at the middle of each step, m
    dp: np.ndarray  # (n, 2, 2) raw chamber pressure change over each step, Pa/s
    dps: np.ndarray  # (n,) raw supply pressure change over each step, Pa/s
    lever: np.ndarray  # (n, 2) lever arms, m/rad


def prepare(motion: Motion, row: Row, mechanics: Mechanics, *, dt: float = 1e-3) -> Prepared:
    """The discrete form of ``motion`` (``mechanics``: ``inverse.inverse_model`` of the row)."""
    q = np.asarray(motion.q, dtype=float)
    v = _step_difference(q, dt)
    acc = np.empty_like(v)
    acc[:-1] = (v[1:] - v[:-1]) / dt
    acc[-1] = acc[-2] if q.shape[0] > 1 else 0.0
    torque, lever, x = inverse_dynamics(mechanics, q, v, acc)
    params = row.params
    p_t = params.fluid.tank_pressure
    implied = np.empty_like(q)
    for j in range(2):
        cyl = params.cylinders[j]
        f_hyd = (motion.pressures[:, j, 0] - p_t) * cyl.piston_area - (motion.pressures[:, j, 1] - p_t) * cyl.ring_area
        implied[:, j] = f_hyd - torque[:, j] / lever[:, j]
    x_mid = x.copy()
    x_mid[1:] = 0.5 * (x[1:] + x[:-1])
    step_speed = _step_difference(x, dt)
    return Prepared(motion=motion, row=row, implied=smooth(implied), piston_speed=smooth(step_speed),
                    piston_step=step_speed, x_mid=x_mid,
                    dp=_step_difference(np.asarray(motion.pressures, dtype=float), dt),
                    dps=_step_difference(np.asarray(motion.supply, dtype=float), dt), lever=lever)


def valve_flows(prep: Prepared, spool: np.ndarray | None = None) -> np.ndarray:
    """(n, 2, 3) the valve flows of every step, per joint: inflow A, inflow B, supply draw, m³/s (``spool`` default
    the motion's)."""
    z = prep.motion.spool if spool is None else spool
    flows = np.empty((z.shape[0], 2, 3))
    _flows(np.ascontiguousarray(z, dtype=float), np.ascontiguousarray(prep.motion.pressures, dtype=float),
           np.ascontiguousarray(prep.motion.supply, dtype=float), prep.row.packed, flows)
    return flows


def continuity(prep: Prepared, flows: np.ndarray) -> dict[str, np.ndarray]:
    """The four chambers' continuity residuals (n,) m³/s, smoothed, from ``valve_flows``. Where a chamber's
    pressure comes within ``CAVITATION_MARGIN`` of the vapour pressure (within ``STUCK_SPAN`` samples), the model
    clamps it and does not conserve its mass: the residual is not judged there (zero)."""
    params = prep.row.params
    beta = params.fluid.bulk_modulus
    low = params.fluid.vapour_pressure + CAVITATION_MARGIN
    out = {}
    for j, joint in enumerate(JOINTS):
        cyl = params.cylinders[j]
        v = prep.piston_step[:, j]
        v_a, v_b = cyl.chamber_volumes(prep.x_mid[:, j])
        raw = np.column_stack([flows[:, j, 0] - cyl.piston_area * v - v_a / beta * prep.dp[:, j, 0],
                               flows[:, j, 1] + cyl.ring_area * v - v_b / beta * prep.dp[:, j, 1]])
        near = minimum_filter1d(prep.motion.pressures[:, j], 2 * STUCK_SPAN + 1, axis=0, mode="nearest") < low
        smoothed = np.where(near, 0.0, smooth(np.where(near, 0.0, raw)))
        out[f"continuity_{joint}_A"], out[f"continuity_{joint}_B"] = smoothed.T
    return out


def torque_balance(prep: Prepared) -> dict[str, np.ndarray]:
    """The two joints' torque-balance residuals (n,) N along the cylinder: the implied seal friction less what the
    model's dry friction allows (its Stribeck level against the motion while the piston slides, anything within
    the breakaway force where it is slower than ``STUCK_SPEED`` anywhere within ``STUCK_SPAN`` samples)."""
    params = prep.row.params
    out = {}
    for j, joint in enumerate(JOINTS):
        fr = params.frictions[j]
        v = prep.piston_speed[:, j]
        implied = prep.implied[:, j]
        level = _levels(np.abs(v), fr.coulomb, fr.static, fr.stribeck_velocity)
        slow = minimum_filter1d(np.abs(v), 2 * STUCK_SPAN + 1, mode="nearest") < STUCK_SPEED
        allowed = np.where(slow, np.clip(implied, -fr.static, fr.static), level * np.sign(v))
        out[f"torque_{joint}"] = implied - allowed
    return out


def supply_balance(prep: Prepared, flows: np.ndarray) -> np.ndarray:
    """(n,) the supply balance residual, m³/s, smoothed."""
    params = prep.row.params
    sup = params.supply
    ps = np.ascontiguousarray(prep.motion.supply, dtype=float)
    relief = np.empty(ps.shape[0])
    _relief(ps, sup.cracking_pressure, sup.override, sup.relief_transition, relief)
    raw = (sup.pump_flow - relief - flows[:, 0, 2] - flows[:, 1, 2]
           - sup.line_volume / params.fluid.bulk_modulus * prep.dps)
    return smooth(raw)


def residuals(motion: Motion, row: Row, mechanics: Mechanics, *, supply_measured: bool = True
              ) -> dict[str, np.ndarray]:
    """The residual of every equation (see the module's docstring) at each of the n samples of ``motion``.

    Args:
      motion: the signals (measured, or a simulation's).
      row: the model judged: its parameters after the effects, the packed kernel row (leakage to tank), payload.
      mechanics: the scene compiled for the inverse dynamics with the row's friction, moving mass and payload
        (``inverse.inverse_model``).
      supply_measured: whether the supply balance can be evaluated.

    Returns:
      name -> (n,) residual, in ``UNITS[name]``.
    """
    prep = prepare(motion, row, mechanics)
    flows = valve_flows(prep)
    out = {**torque_balance(prep), **continuity(prep, flows)}
    if supply_measured:
        out[SUPPLY] = supply_balance(prep, flows)
    return out


@jit
def _relief(ps: np.ndarray, cracking: float, override: float, transition: float, out: np.ndarray) -> None:
    for k in range(ps.shape[0]):
        out[k] = relief_flow(ps[k], cracking, override, transition)[0]


@jit
def _levels_jit(speed: np.ndarray, coulomb: float, static: float, stribeck: float, out: np.ndarray) -> None:
    for k in range(speed.shape[0]):
        out[k] = dry_friction_level(speed[k], coulomb, static, stribeck)


def _levels(speed: np.ndarray, coulomb: float, static: float, stribeck: float) -> np.ndarray:
    """(n,) the Stribeck level at piston speeds ``speed`` (n,) m/s, N."""
    out = np.empty(speed.shape[0])
    _levels_jit(np.ascontiguousarray(speed, dtype=float), coulomb, static, stribeck, out)
    return out
