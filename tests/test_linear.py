"""The linear model against finite differences of the non-linear one (MuJoCo for the leg, the valve laws for the
chambers), at the three operating points of Table 2."""

from __future__ import annotations

import control
import mujoco
import numpy as np
import pytest

from hyq_mj import HydraulicParams, Simulator
from hyq_mj.control.paper import OPERATING_POINTS
from hyq_mj.leg.conventions import model_from_paper
from hyq_mj.hydraulics.valve import orifice_flow
from hyq_mj.design.linear import operating_point, siso, state_space
from hyq_mj.design.valve_bench import FrequencyResponse

POINTS = [model_from_paper(p) for p in OPERATING_POINTS]


def _leg_acceleration(sim: Simulator, q: np.ndarray, dq: np.ndarray, pressures: np.ndarray) -> np.ndarray:
    """Joint accelerations from MuJoCo's forces and inertia with the cylinder forces of ``pressures``, the foot
    spring locked (as in the linear model) and no dry friction (the linear model has none)."""
    m, d, idx = sim.model, sim.data, sim.index
    d.qpos[idx.qpos], d.qvel[:] = q, 0.0
    d.qvel[idx.dof] = dq
    cyl, p_t = sim.params.cylinder, sim.params.fluid.tank_pressure
    d.ctrl[:] = [cyl.force(*pressures[j], p_t) for j in range(2)]
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    return np.linalg.solve(full[np.ix_(idx.dof, idx.dof)], d.qfrc_smooth[idx.dof])


@pytest.mark.parametrize("q0", POINTS, ids=["PID1", "PID2", "PID3"])
def test_leg_rows_match_finite_differences_of_mujoco(q0):
    op = operating_point(q0)
    a = state_space(op).A
    sim = Simulator()
    sim.reset(q0)
    sim.model.tendon_frictionloss[:] = 0.0
    sim.model.dof_frictionloss[:] = 0.0
    p0 = sim.pressures
    base = _leg_acceleration(sim, q0, np.zeros(2), p0)
    np.testing.assert_allclose(base, 0.0, atol=1e-6)  # the operating point is an equilibrium
    for j in range(2):
        h = 1e-6
        dq_plus = _leg_acceleration(sim, q0 + np.eye(2)[j] * h, np.zeros(2), p0)
        dq_minus = _leg_acceleration(sim, q0 - np.eye(2)[j] * h, np.zeros(2), p0)
        np.testing.assert_allclose((dq_plus - dq_minus) / (2 * h), a[10:12, 8 + j], rtol=2e-3, atol=1e-3)
        v = _leg_acceleration(sim, q0, np.eye(2)[j] * 1e-4, p0) / 1e-4
        np.testing.assert_allclose(v, a[10:12, 10 + j], rtol=2e-3, atol=1e-3)
        for chamber in range(2):
            dp = np.zeros((2, 2))
            dp[j, chamber] = 1e3
            per_pa = (_leg_acceleration(sim, q0, np.zeros(2), p0 + dp) - base) / 1e3
            np.testing.assert_allclose(per_pa, a[10:12, 4 + 2 * j + chamber], rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("q0", POINTS, ids=["PID1", "PID2", "PID3"])
def test_chamber_rows_match_the_valve_laws(q0):
    p = HydraulicParams()
    op = operating_point(q0)
    a, b = state_space(op).A, state_space(op).B
    kv, g, dpt = p.valve.flow_coefficient, p.valve.leakage_conductance, p.valve.transition_pressure
    p_s, p_t, beta = op.supply_pressure, p.fluid.tank_pressure, p.fluid.bulk_modulus
    a1, c_cp = p.cylinder.piston_area, p.cylinder.cross_leakage

    def rate_a(j: int, opening: float, pa: float, pb: float, v: float) -> float:
        """dp_A/dt of the critically lapped (compensated) valve, eq. 8-11."""
        q_in = orifice_flow(kv, max(opening, 0.0), p_s - pa, dpt)[0] - orifice_flow(kv, max(-opening, 0.0), pa - p_t, dpt)[0]
        q_in += g * (p_s - pa) - g * (pa - p_t) - c_cp * (pa - pb)
        return beta / op.volumes[j, 0] * (q_in - a1 * v)

    for j in range(2):
        pa, pb = op.pressures[j]
        row = 4 + 2 * j
        h = 1e2
        assert (rate_a(j, 0, pa + h, pb, 0) - rate_a(j, 0, pa - h, pb, 0)) / (2 * h) == pytest.approx(a[row, row], rel=1e-6)
        assert (rate_a(j, 0, pa, pb + h, 0) - rate_a(j, 0, pa, pb - h, 0)) / (2 * h) == pytest.approx(a[row, row + 1], rel=1e-6)
        v = 1e-6
        per_v = (rate_a(j, 0, pa, pb, v) - rate_a(j, 0, pa, pb, -v)) / (2 * v)
        assert per_v * op.lever_arm[j] == pytest.approx(a[row, 10 + j], rel=1e-6)
        # the flow gain: the average of the two metering edges the chamber sees (opening > 0 and < 0)
        e = 1e-6
        up = (rate_a(j, e, pa, pb, 0) - rate_a(j, 0, pa, pb, 0)) / e
        down = (rate_a(j, 0, pa, pb, 0) - rate_a(j, -e, pa, pb, 0)) / e
        assert 0.5 * (up + down) == pytest.approx(a[row, 2 * j], rel=1e-4)
    assert b[1, 0] == pytest.approx((2 * np.pi * p.valve.spool_frequency) ** 2)


def test_siso_forms_and_the_viscous_friction():
    op = operating_point(POINTS[1])
    for joint in (0, 1):
        damped = np.roots(siso(op, joint).den[0][0])
        bare = np.roots(siso(op, joint, viscous=False).den[0][0])
        assert len(damped) == len(bare) == 6  # spool 2, chambers 2, joint 2
        # the oil-column resonance (the oscillatory pair below the 35 Hz spool): viscous seal friction damps it
        def oil(poles: np.ndarray) -> complex:
            oscillatory = poles[poles.imag > 10]
            return oscillatory[np.argmin(np.abs(oscillatory))]

        assert 50 < oil(damped).imag < 2 * np.pi * 35
        assert oil(damped).real < oil(bare).real < 0
    with pytest.raises(ValueError, match="joint must be 0"):
        siso(op, 2)


@pytest.mark.parametrize("opening", [0.02, -0.02, 0.2])
def test_flowing_operating_point_balances_flows_and_forces(opening):
    """With the valve open, the pressures and speed make eq. 8-9's flows equal the swept ones and the cylinder force
    equal the holding force plus the viscous friction; K_q and K_c are the open edges' derivatives."""
    p = HydraulicParams()
    q0 = POINTS[1]
    rest = operating_point(q0)
    op = operating_point(q0, opening=(opening, 0.0))
    kv, g, dpt = p.valve.flow_coefficient, p.valve.leakage_conductance, p.valve.transition_pressure
    p_s, p_t = op.supply_pressure, p.fluid.tank_pressure
    a1, a2 = p.cylinder.piston_area, p.cylinder.ring_area
    pa, pb = op.pressures[0]
    v = op.piston_velocity[0]
    a = abs(opening)

    def chamber_flows(pa: float, pb: float, a: float) -> tuple[float, float]:
        if opening > 0:
            qa, qb = orifice_flow(kv, a, p_s - pa, dpt)[0], -orifice_flow(kv, a, pb - p_t, dpt)[0]
        else:
            qa, qb = -orifice_flow(kv, a, pa - p_t, dpt)[0], orifice_flow(kv, a, p_s - pb, dpt)[0]
        cross = p.cylinder.cross_leakage * (pa - pb)
        return qa + g * (p_s - 2 * pa + p_t) - cross, qb + g * (p_s - 2 * pb + p_t) + cross

    qa, qb = chamber_flows(pa, pb, a)
    assert np.sign(v) == np.sign(opening)
    assert qa == pytest.approx(a1 * v, rel=1e-8) and qb == pytest.approx(-a2 * v, rel=1e-8)
    viscous = p.friction.viscous + rest.joint_damping[0] / rest.lever_arm[0] ** 2
    assert p.cylinder.force(pa, pb, p_t) == pytest.approx(rest.force[0] + viscous * v, abs=1e-6)
    assert op.force[0] == pytest.approx(rest.force[0] + viscous * v)
    # the gains against finite differences of the same flows
    h, e = 1e2, 1e-7
    kc_a = -(chamber_flows(pa + h, pb, a)[0] - chamber_flows(pa - h, pb, a)[0]) / (2 * h)
    kc_b = -(chamber_flows(pa, pb + h, a)[1] - chamber_flows(pa, pb - h, a)[1]) / (2 * h)
    np.testing.assert_allclose(op.flow_pressure[0] + p.cylinder.cross_leakage, [kc_a, kc_b], rtol=1e-5)
    kq_a = (chamber_flows(pa, pb, a + e)[0] - chamber_flows(pa, pb, a - e)[0]) / (2 * e) * np.sign(opening)
    kq_b = -(chamber_flows(pa, pb, a + e)[1] - chamber_flows(pa, pb, a - e)[1]) / (2 * e) * np.sign(opening)
    np.testing.assert_allclose(op.flow_gain[0], [kq_a, kq_b], rtol=1e-5)
    assert np.all(op.flow_pressure[0] > 10 * rest.flow_pressure[0])  # the open valve's K_c dwarfs the leakage
    # the knee, left closed, keeps its rest values
    np.testing.assert_allclose(op.pressures[1], rest.pressures[1])
    assert op.piston_velocity[1] == 0.0


def test_direction_picks_the_metering_edges_and_bad_input_is_named():
    q0 = POINTS[0]
    up, down, mean = (operating_point(q0, direction=d) for d in (1, -1, 0))
    p = HydraulicParams()
    kv, dpt, p_t = p.valve.flow_coefficient, p.valve.transition_pressure, p.fluid.tank_pressure
    p_s = up.supply_pressure
    for j in range(2):
        pa, pb = up.pressures[j]
        edge = [orifice_flow(kv, 1.0, dp, dpt)[0] for dp in (p_s - pa, pb - p_t, pa - p_t, p_s - pb)]
        np.testing.assert_allclose(up.flow_gain[j], edge[:2], rtol=1e-12)  # P->A fills A, B->T drains B
        np.testing.assert_allclose(down.flow_gain[j], edge[2:], rtol=1e-12)  # A->T drains A, P->B fills B
    np.testing.assert_allclose(0.5 * (up.flow_gain + down.flow_gain), mean.flow_gain)
    assert not np.allclose(up.flow_gain, down.flow_gain)  # the asymmetric cylinder under load
    for bad in (2, True):
        with pytest.raises(ValueError, match="direction must be"):
            operating_point(q0, direction=bad)
    with pytest.raises(ValueError, match="opening must be within"):
        operating_point(q0, opening=1.5)
    with pytest.raises(ValueError, match="opening must be two finite numbers"):
        operating_point(q0, opening=(0.1, float("nan")))


def test_siso_with_the_bench_fitted_valve_is_the_papers_seventh_order_form():
    # a lag as the bench fits it: 36 Hz second order (ζ 0.6) in series with a 90 Hz first order
    bench = FrequencyResponse(np.array([1.0]), np.array([1.0 + 0j]), 1.0, (36.0, 0.6, 90.0), 0.0)
    lag = bench.transfer_function()
    assert lag.dcgain() == pytest.approx(1.0)
    np.testing.assert_allclose(control_response(lag, [5.0, 40.0]), bench.fitted(np.array([5.0, 40.0])), rtol=1e-9)
    op = operating_point(POINTS[1])
    for joint in (0, 1):
        paper = siso(op, joint, valve=lag)
        ours = siso(op, joint)
        assert len(paper.poles()) == 7 and len(ours.poles()) == 6
        # the same plant where both valve models are flat (well below the valve's bandwidth)
        np.testing.assert_allclose(control_response(paper, [0.5]), control_response(ours, [0.5]), rtol=5e-3)
    with pytest.raises(ValueError, match="unit DC gain"):
        siso(op, 0, valve=2 * lag)


def control_response(system, frequency_hz) -> np.ndarray:
    return control.frequency_response(system, 2 * np.pi * np.asarray(frequency_hz)).complex
