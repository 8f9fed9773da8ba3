"""One row of the engine: the nominal parameters and an effect set turned into what the compiled step and MuJoCo
read (the packed kernel row, the per-row MuJoCo fields)."""

from __future__ import annotations

import dataclasses
from typing import Iterable, Sequence

import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect, EffectError
from hyq_mj.hydraulics.params import HydraulicParams


@dataclasses.dataclass(frozen=True)
class Row:
    """What one simulation of the engine runs.

    Attributes:
      nominal: the parameters given.
      effects: the effect records given, in order.
      params: the nominal as the effects change them (what the step integrates).
      packed: (PARAM_SIZE,) the kernel's parameter row.
      damping: (2,) the cylinder tendons' viscous friction, N·s/m.
      armature: (2,) the cylinder tendons' moving mass, kg.
      payload: mass added at the foot, kg.
      sensors: the effects that act on trajectories, in order.
    """

    nominal: HydraulicParams
    effects: tuple[Effect, ...]
    params: HydraulicParams
    packed: np.ndarray
    damping: np.ndarray
    armature: np.ndarray
    payload: float
    sensors: tuple[Effect, ...]

    @property
    def initial_friction(self) -> np.ndarray:
        """(2,) the dry-friction level of cylinders at rest, N: the breakaway force, or 0 under a dynamic law."""
        out = np.empty(2)
        for j in range(2):
            o = j * L.JOINT_PARAMS
            out[j] = 0.0 if self.packed[o + L.FRICTION_LAW] else self.packed[o + L.F_STATIC]
        return out


def effect_set(effects: Iterable[Effect], where: str = "effects") -> tuple[Effect, ...]:
    """``effects`` checked: records of ``hyq_mj.engine.effects``, at most one of each kind."""
    if isinstance(effects, Effect):
        effects = (effects,)
    try:
        out = tuple(effects)
    except TypeError:
        raise EffectError(f"{where} must be a sequence of effect records, got {effects!r}") from None
    seen = set()
    for e in out:
        if not isinstance(e, Effect):
            raise EffectError(f"{where} must hold effect records (hyq_mj.engine.effects), got {type(e).__name__}")
        if e.NAME in seen:
            raise EffectError(f"{where}: {e.NAME} given twice; combine its parameters into one record")
        seen.add(e.NAME)
    return out


def build_row(nominal: HydraulicParams, effects: Sequence[Effect], *, closed_lengths: np.ndarray,
              substep: float, spools: dict | None = None) -> Row:
    """The row that runs ``nominal`` with ``effects`` applied in order.

    Args:
      closed_lengths: (2,) pin-to-pin length of each cylinder at x = 0, m (from the MJCF tendon range).
      substep: the hydraulic integration step, s (the spool transition is exact for it).
    """
    params = nominal
    for effect in effects:
        params = effect.apply(params)
    packed = pack(params, closed_lengths=closed_lengths, substep=substep, spools=spools)
    for effect in effects:
        effect.pack(packed)
    return Row(
        nominal=nominal,
        effects=tuple(effects),
        params=params,
        packed=packed,
        damping=np.array([f.viscous for f in params.frictions]),
        armature=np.array([c.moving_mass for c in params.cylinders]),
        payload=float(sum(e.payload() for e in effects)),
        sensors=tuple(e for e in effects if e.senses),
    )


def pack(params: HydraulicParams, *, closed_lengths: np.ndarray, substep: float,
         spools: dict | None = None) -> np.ndarray:
    """The kernel's parameter row of ``params``, shape (PARAM_SIZE,), every effect column at its null value.

    ``spools``, if given, is a dict the caller keeps for one batch of rows: the spool transitions (a matrix
    exponential each) are computed once per distinct valve and step, and looked up there after.
    """
    row = np.zeros(L.PARAM_SIZE)
    for j, (valve, cyl, fr) in enumerate(zip(params.valves, params.cylinders, params.frictions)):
        o = j * L.JOINT_PARAMS
        key = (valve.spool_frequency, valve.spool_damping, substep)
        if spools is None or key not in spools:
            transition = valve.spool_transition(substep)
            if spools is not None:
                spools[key] = transition
        phi, gamma = transition if spools is None else spools[key]
        ov_pos, ov_neg = valve.overlaps
        row[o + L.KV] = valve.flow_coefficient
        row[o + L.LEAK] = valve.leakage_conductance
        row[o + L.DP_T] = valve.transition_pressure
        row[o + L.OV_POS] = ov_pos
        row[o + L.OV_NEG] = ov_neg
        row[o + L.PHI : o + L.PHI + 4] = phi.ravel()
        row[o + L.GAMMA : o + L.GAMMA + 2] = gamma
        row[o + L.AREA_A] = cyl.piston_area
        row[o + L.AREA_B] = cyl.ring_area
        row[o + L.V0] = cyl.hose_volume + cyl.dead_volume
        row[o + L.STROKE] = cyl.stroke
        row[o + L.CLOSED_LENGTH] = closed_lengths[j]
        row[o + L.CROSS_LEAK] = cyl.cross_leakage
        row[o + L.F_COULOMB] = fr.coulomb
        row[o + L.F_STATIC] = fr.static
        row[o + L.V_STRIBECK] = fr.stribeck_velocity
        row[o + L.AIR_INDEX] = 1.0
    row[L.BETA] = params.fluid.bulk_modulus
    row[L.P_TANK] = params.fluid.tank_pressure
    row[L.P_VAPOUR] = params.fluid.vapour_pressure
    row[L.Q_PUMP] = params.supply.pump_flow
    row[L.P_CRACK] = params.supply.cracking_pressure
    row[L.K_RELIEF] = params.supply.override
    row[L.W_RELIEF] = params.supply.relief_transition
    row[L.V_SUPPLY] = params.supply.line_volume
    return row
