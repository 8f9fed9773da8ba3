"""Whether the explicit 1 kHz coupling of MuJoCo and the oil columns is stable for a parameter set."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hyq_mj.leg import scenes as leg_model
from hyq_mj.engine import layout as L
from hyq_mj.engine.rest import lever_arms
from hyq_mj.leg.scenes import LegIndex

LIMIT = 1.0  # largest ω·h accepted: measured, the 1 kHz coupling blows up near ω·h = 1.75 under random commands
GOOD = 0.5  # ω·h of the finer step suggested


def oil_column_frequencies(model: mujoco.MjModel, data: mujoco.MjData, index: LegIndex, packed: np.ndarray,
                           state: np.ndarray) -> np.ndarray:
    """(2,) natural frequency of each joint on its oil column, rad/s, at the state in ``data``/``state``.

    The oil column's stiffness at the piston, ``k = β (A_1² / V_A + A_2² / V_B)``, turned into joint space by the
    lever arm and set against the joint's own inertia (MuJoCo's joint-space mass matrix, moving mass included):
    ``ω = L sqrt(k / M_jj)`` (Merritt, Hydraulic Control Systems §6.3).
    """
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    out = np.empty(2)
    lever = lever_arms(model, data, index)
    for j, dof in enumerate(index.dof):
        p, o = j * L.JOINT_PARAMS, j * L.JOINT_STATE
        x = state[o + L.LENGTH] - packed[p + L.CLOSED_LENGTH]
        a1, a2 = packed[p + L.AREA_A], packed[p + L.AREA_B]
        v_a = packed[p + L.V0] + a1 * x
        v_b = packed[p + L.V0] + a2 * (packed[p + L.STROKE] - x)
        k = packed[L.BETA] * (a1 * a1 / v_a + a2 * a2 / v_b)
        out[j] = abs(lever[j]) * math.sqrt(k / full[dof, dof])
    return out


def check(omega: np.ndarray, timestep: float, row: int, nsim: int) -> None:
    """Raise ``ValueError`` if ``omega`` (2,) rad/s is too fast for ``timestep`` s, naming the step that serves."""
    worst = int(np.argmax(omega))
    wh = float(omega[worst] * timestep)
    if wh <= LIMIT:
        return
    finer = 1e-3 / math.ceil(omega[worst] * 1e-3 / GOOD)
    where = "" if nsim == 1 else f" (row {row})"
    raise ValueError(
        f"the {leg_model.JOINTS[worst]}'s oil column{where} oscillates at {omega[worst] / (2 * math.pi):.0f} Hz: too "
        f"stiff for a {timestep * 1e3:g} ms step (ω·h = {wh:.2f} > {LIMIT}); use timestep={finer:.3g} "
        f"(1 ms / {round(1e-3 / finer)}) or a softer bulk modulus or larger volumes")
