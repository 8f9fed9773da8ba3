"""The digital PID (eq. 16-19) and the overlap compensation."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj import ValveParams
from hyq_mj.control.deadband import InverseDeadband
from hyq_mj.control.pid import DigitalPID, PIDGains
from hyq_mj.hydraulics.valve import openings


def test_pid_matches_a_hand_computed_sequence():
    ts = 1e-3
    pid = DigitalPID(PIDGains(kp=(2.0, 1.0), ki=(10.0, 0.0), kd=(0.01, 0.0)), ts, limit=None)
    errors = [0.1, 0.3, -0.2]
    # by hand, hip: P = 2e; I_k = I_{k-1} + 10·1e-3·(e_k + e_{k-1})/2 with e_{-1} = e_0; D = 0.01 (e_k - e_{k-1}) / 1e-3
    expected_hip = [
        2 * 0.1 + 10e-3 * 0.1 + 0.0,
        2 * 0.3 + (10e-3 * 0.1 + 10e-3 * 0.2) + 0.01 * 0.2 / 1e-3,
        2 * -0.2 + (10e-3 * 0.1 + 10e-3 * 0.2 + 10e-3 * 0.05) + 0.01 * -0.5 / 1e-3,
    ]
    for e, want in zip(errors, expected_hip):
        u = pid(np.array([e, e]))
        assert u[0] == pytest.approx(want)
        assert u[1] == pytest.approx(1.0 * e)


def test_pid_limit_stops_the_integral_winding_up():
    pid = DigitalPID(PIDGains(kp=(1.0, 1.0), ki=(100.0, 100.0), kd=(0.0, 0.0)), 1e-3, limit=0.5)
    for _ in range(100):
        u = pid(np.array([1.0, 1.0]))
    assert np.all(u == 0.5)
    assert np.all(pid.integral < 0.5)  # held while saturated
    free = DigitalPID(PIDGains(kp=(1.0, 1.0), ki=(100.0, 100.0), kd=(0.0, 0.0)), 1e-3, limit=None)
    for _ in range(100):
        free(np.array([1.0, 1.0]))
    assert np.all(free.integral > 9.0)


def test_pid_gains_are_validated():
    with pytest.raises(ValueError, match="PIDGains.kp"):
        PIDGains(kp=(1.0,), ki=(0.0, 0.0), kd=(0.0, 0.0))
    with pytest.raises(ValueError, match="PIDGains.ki"):
        PIDGains(kp=(1.0, 1.0), ki=(-1.0, 0.0), kd=(0.0, 0.0))


def test_inverse_deadband_restores_the_opening():
    valve = ValveParams()
    comp = InverseDeadband(valve, width=0.01)
    op, on = valve.overlaps
    cs = np.linspace(-1, 1, 2001)
    u = comp(cs)
    assert np.all(np.diff(u) >= 0)  # monotonic
    assert np.max(np.abs(np.diff(u))) < 0.3 * (cs[1] - cs[0]) / 0.01 * 1.01  # continuous: no jump at zero
    for c, command in zip(cs, u):
        a_pos, a_neg = openings(command, op, on)
        want = max(abs(c) - 0.01, 0.0) / 0.99
        assert (a_pos if c > 0 else a_neg) == pytest.approx(want, abs=1e-12)
