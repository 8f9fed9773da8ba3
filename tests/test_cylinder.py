"""The cylinder in the full simulator: steady speed from the orifice equation, mass balance, stiction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.optimize

from hyq_mj import HydraulicParams, Simulator

from conftest import no_leakage


def test_steady_piston_speed_for_a_fixed_opening_against_a_known_load():
    """Hip valve at a fixed opening, gravity off: the load is the seal friction, c·v + F_C.

    A viscous coefficient of 5000 N·s/m (ten times Table 1's) damps the oil-column oscillation so that the speed
    settles within the stroke; joint damping is switched off so that the load is known exactly.
    """
    params = HydraulicParams()
    params = dataclasses.replace(params, friction=dataclasses.replace(params.friction, viscous=5000.0))
    sim = Simulator(params=params)
    sim.model.opt.gravity[:] = 0.0
    sim.model.dof_damping[:] = 0.0
    sim.reset(np.radians([-45.0, 60.0]))
    p = sim.params
    opening = 0.05
    u = p.valve.overlaps[0] + (1 - p.valve.overlaps[0]) * opening
    speeds, supply = [], []
    for _ in range(250):
        sim.step([u, 0.0])
        speeds.append(sim.piston_velocity[0])
        supply.append(sim.supply_pressure)
    v_sim = np.mean(speeds[150:])
    assert np.std(speeds[150:]) < 0.01 * v_sim  # steady
    # Hand value from eq. 8-9 (turbulent) and eq. 12 with the supply pressure the simulator holds:
    k, a1, a2 = p.valve.flow_coefficient * opening, p.cylinder.piston_area, p.cylinder.ring_area
    p_s, p_t = np.mean(supply[150:]), p.fluid.tank_pressure

    def balance(v: float) -> float:
        p_a = p_s - (a1 * v / k) ** 2 / 2
        p_b = p_t + (a2 * v / k) ** 2 / 2
        return (p_a - p_t) * a1 - (p_b - p_t) * a2 - (p.friction.viscous * v + p.friction.coulomb)

    v_hand = scipy.optimize.brentq(balance, 1e-4, 1.0)
    assert v_sim == pytest.approx(v_hand, rel=0.01)
    assert 0.05 < v_hand < 0.2  # m/s: a real speed, not a stall


def test_integrated_flows_equal_volume_change_plus_compression():
    """Σ Q_in dt = ΔV + Σ V_mid/β Δp per chamber, with ΔV from MuJoCo's own cylinder lengths."""
    sim = Simulator()
    sim.reset(np.radians([-30.0, 60.0]))
    cyl, beta = sim.params.cylinder, sim.params.fluid.bulk_modulus
    base = cyl.hose_volume + cyl.dead_volume
    x0 = sim.piston_position
    rng = np.random.default_rng(5)
    compression = np.zeros((2, 2))
    lowest = np.inf
    for k in range(1500):
        u = 0.3 * np.sin(2 * math.pi * np.array([1.5, 2.0]) * k * 1e-3)
        x_old, p_old = sim.piston_position, sim.pressures
        sim.step(u + rng.normal(0, 0.01, 2))
        lowest = min(lowest, sim.pressures.min())
        x_mid = 0.5 * (x_old + sim.piston_position)
        v_mid = np.stack([base + cyl.piston_area * x_mid, base + cyl.ring_area * (cyl.stroke - x_mid)], axis=1)
        compression += v_mid / beta * (sim.pressures - p_old)
    assert lowest > 10 * sim.params.fluid.vapour_pressure  # the cavitation clamp never acted in this run
    dx = sim.piston_position - x0
    volume_change = np.stack([cyl.piston_area * dx, -cyl.ring_area * dx], axis=1)
    inflow = sim.inflow_volumes
    np.testing.assert_allclose(inflow, volume_change + compression, rtol=1e-6, atol=1e-6 * np.abs(inflow).max())
    assert np.abs(volume_change).max() > 1e-6  # the pistons really moved


def _held(load_factor: float) -> tuple[float, float, float]:
    """Piston displacement (m) over 0.3 s after an extra hip load of ``load_factor`` × breakaway, the load (N) and
    the oil columns' stiffness there (N/m)."""
    sim = Simulator(params=no_leakage())
    sim.reset(np.radians([-30.0, 60.0]))
    for _ in range(50):
        sim.step([0.0, 0.0])
    x0 = sim.piston_position[0]
    extra = load_factor * sim.params.friction.static
    sim.data.qfrc_applied[sim.index.dof[0]] = extra * sim.lever_arm[0]
    for _ in range(300):
        sim.step([0.0, 0.0])
    cyl, beta = sim.params.cylinder, sim.params.fluid.bulk_modulus
    v_a, v_b = cyl.chamber_volumes(x0)
    stiffness = beta * (cyl.piston_area**2 / v_a + cyl.ring_area**2 / v_b)
    return abs(sim.piston_position[0] - x0), extra, stiffness


def test_a_joint_loaded_below_breakaway_does_not_creep():
    moved, extra, stiffness = _held(0.5)
    assert moved < 1e-7  # m, against 4.5e-5 m if the oil column alone took the load
    assert moved < 1e-2 * extra / stiffness


def test_a_joint_loaded_above_breakaway_moves_onto_the_oil_column():
    moved, extra, stiffness = _held(3.0)
    # It slides onto the oil column and sticks again wherever the spring force is within the breakaway force of
    # the load (a suddenly applied load overshoots): |K x - F| <= F_S.
    f_s = HydraulicParams().friction.static
    assert (extra - f_s) / stiffness * 0.95 <= moved <= (extra + f_s) / stiffness * 1.05
