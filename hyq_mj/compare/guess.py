"""Guesses of the states a recording did not measure: chamber pressures from the load balance and the command
history, the supply pressure from the pump and relief valve."""

from __future__ import annotations

from typing import Callable

import numpy as np

from hyq_mj.compare.inverse import cylinder_forces
from hyq_mj.compare.signals import smooth
from hyq_mj.compare.simulate import simulate
from hyq_mj.engine.engine import Engine
from hyq_mj.engine.rest import steady_supply_pressure
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.recordings.base import Recording


def supply_guess(recording: Recording, params: HydraulicParams) -> np.ndarray:
    """(T,) the supply pressure, Pa: its steady value with the valves closed (the relief valve holds it near
    there while the pump's flow is not all drawn)."""
    return np.full(len(recording), steady_supply_pressure(params))


def pressure_guess(recording: Recording, params: HydraulicParams, scene: str, spool: np.ndarray) -> np.ndarray:
    """(T, 2, 2) chamber pressures [joint, A/B], Pa, that produce the force the measured motion needs.

    The force comes from MuJoCo's inverse dynamics at the smoothed measured motion (``inverse.cylinder_forces``).
    Its split between the chambers (the common level, which the force does not fix) follows the command history,
    roughly: at mid-supply pressure while the valve sits inside its overlap (held from the last open sample), up
    to a quarter of the supply pressure above it (P->A open) or below it (P->B open) as the spool opens past the
    overlap, the full shift at a quarter of the opening. ``pressure_history`` refines it by simulation.
    """
    ps = steady_supply_pressure(params)
    p_t = params.fluid.tank_pressure
    forces = cylinder_forces(recording, scene, params)
    out = np.empty((len(recording), 2, 2))
    for j, (cyl, valve) in enumerate(zip(params.cylinders, params.valves)):
        a1, a2 = cyl.piston_area, cyl.ring_area
        ov_pos, ov_neg = valve.overlaps
        level = 0.5 * (ps + p_t)
        for k in range(len(recording)):
            z = spool[k, j]
            if z > ov_pos:  # P->A, B->T open: A high, B low
                level = 0.5 * (ps + p_t) + 0.25 * (ps - p_t) * min(1.0, (z - ov_pos) / (1 - ov_pos) * 4)
            elif -z > ov_neg:
                level = 0.5 * (ps + p_t) - 0.25 * (ps - p_t) * min(1.0, (-z - ov_neg) / (1 - ov_neg) * 4)
            # pa = level + l a1, pb = level' with force (pa - p_t) a1 - (pb - p_t) a2 = F along (a1, -a2)
            lam = (forces[k, j] - (level - p_t) * (a1 - a2)) / (a1 * a1 + a2 * a2)
            out[k, j] = np.clip([level + lam * a1, level - lam * a2], 2e4, ps)
    return out


def pressure_history(recording: Recording, params: HydraulicParams, scene: str, spool: np.ndarray,
                     spool_velocity: np.ndarray, make_engine: Callable[[int], Engine], *,
                     window: int = 250) -> np.ndarray:
    """(T, 2, 2) chamber pressures, Pa, that the command history leaves, for a recording without pressure
    sensors: one simulation along the recording in ``window``-sample pieces, each started at the smoothed
    measured angles and velocities and at the pressures the piece before ended with (the first at the load
    balance, ``pressure_guess``). The force the pressures make is fixed by the motion; their common level, which
    the angles cannot show, is a memory of the valve's openings, and this carries it from window to window.
    """
    n = len(recording)
    out = np.empty((n, 2, 2))
    out[0] = pressure_guess(recording, params, scene, spool)[0]
    q, dq = smooth(recording.q), smooth(recording.q, deriv=1)
    supply = steady_supply_pressure(params)
    engine = make_engine(1)
    u = np.asarray(recording.u, dtype=float)
    for s in range(0, n - 1, window):
        steps = min(window, n - 1 - s)
        x = np.concatenate([q[s], dq[s], out[s].ravel(), [supply]])[None]
        traj = simulate(engine, x, spool[s : s + 1], spool_velocity[s : s + 1], u[None, s + 1 : s + 1 + steps])
        out[s + 1 : s + 1 + steps] = traj.pressures[0]
    return out
