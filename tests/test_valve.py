"""Valve laws: overlap, orifice flow (eq. 8-9), spool dynamics, and that the valve never creates power."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from hyq_mj import ValveParams
from hyq_mj.hydraulics.valve import openings, orifice_flow


def test_overlap_closes_the_valve_and_full_command_opens_fully():
    v = ValveParams()
    op, on = v.overlaps
    assert openings(0.0, op, on) == (0.0, 0.0)
    assert openings(0.99 * op, op, on) == (0.0, 0.0)
    assert openings(-0.99 * on, op, on) == (0.0, 0.0)
    assert openings(1.0, op, on) == (1.0, 0.0)
    assert openings(-1.0, op, on) == (0.0, 1.0)
    assert openings(1.05, op, on) == (1.0, 0.0)  # saturation at the nominal opening
    a, _ = openings(op + 0.5 * (1 - op), op, on)
    assert a == pytest.approx(0.5)


def test_orifice_is_eq_8_away_from_zero_and_laminar_near_it():
    k, dpt = 8.33e-8, 5e4
    for dp in (1e6, 5e6, 1.6e7):
        q, _ = orifice_flow(k, 0.7, dp, dpt)
        assert q == pytest.approx(k * 0.7 * math.sqrt(2 * dp), rel=2e-3)
        assert orifice_flow(k, 0.7, -dp, dpt)[0] == pytest.approx(-q)
    q0, g0 = orifice_flow(k, 1.0, 0.0, dpt)
    assert q0 == 0.0 and g0 == pytest.approx(k * math.sqrt(2) / math.sqrt(dpt))


def test_orifice_derivative_matches_finite_differences():
    k, dpt = 8.33e-8, 5e4
    for dp in (-3e6, -2e4, 0.0, 1e3, 7e4, 9e6):
        eps = 1e-3 * max(abs(dp), dpt)
        fd = (orifice_flow(k, 0.4, dp + eps, dpt)[0] - orifice_flow(k, 0.4, dp - eps, dpt)[0]) / (2 * eps)
        assert orifice_flow(k, 0.4, dp, dpt)[1] == pytest.approx(fd, rel=1e-5)


def test_valve_never_creates_hydraulic_power():
    """Every metering edge and leakage path carries flow from high to low pressure: Q·Δp >= 0."""
    rng = np.random.default_rng(0)
    v = ValveParams()
    op, on = v.overlaps
    g = v.leakage_conductance
    for _ in range(2000):
        z = rng.uniform(-1.2, 1.2)
        p_s, p_a, p_b, p_t = rng.uniform(0, 2e7, 4)
        a_pos, a_neg = openings(z, op, on)
        edges = [(a_pos, p_s - p_a), (a_neg, p_a - p_t), (a_neg, p_s - p_b), (a_pos, p_b - p_t)]
        dissipated = sum(
            (orifice_flow(v.flow_coefficient, a, dp, v.transition_pressure)[0] + g * dp) * dp for a, dp in edges
        )
        assert dissipated >= 0.0
        for a, dp in edges:
            assert orifice_flow(v.flow_coefficient, a, dp, v.transition_pressure)[0] * dp >= 0.0


def test_spool_transition_is_the_exact_second_order_response():
    v = ValveParams()
    w, zeta = 2 * math.pi * v.spool_frequency, v.spool_damping
    dt = 1e-3
    phi, gamma = v.spool_transition(dt)
    x = np.zeros(2)
    for _ in range(20):
        x = phi @ x + gamma * 0.6
    ode = scipy.integrate.solve_ivp(
        lambda t, y: [y[1], w * w * (0.6 - y[0]) - 2 * zeta * w * y[1]], (0, 20 * dt), [0, 0], rtol=1e-11, atol=1e-12
    )
    np.testing.assert_allclose(x, ode.y[:, -1], rtol=1e-7, atol=1e-9)
    # -3 dB near the natural frequency for a damping of 0.7
    s = 1j * w
    assert abs(w * w / (s * s + 2 * zeta * w * s + w * w)) == pytest.approx(1 / math.sqrt(2), abs=0.01)
