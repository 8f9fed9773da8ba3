"""PID tuning on the linear model against the paper's step specification, and the fast loop against python-control."""

from __future__ import annotations

import control
import numpy as np
import pytest

from hyq_mj.design import points as design
from hyq_mj.design.linear import operating_point, siso
from hyq_mj.design.tuning import Specification, _FastLoop, closed_loop, discretise, fast_metrics, pid_transfer_function, step_metrics, tune

KNEE = 1
HIP = 0


@pytest.fixture(scope="module")
def knee_plants():
    speeds = design.walking_speeds()
    return design.design_plants(design.POINTS[1], KNEE, float(speeds[1, KNEE]))


def test_fast_loop_matches_python_control(knee_plants):
    spec = Specification()
    plant = discretise(knee_plants.flowing[0])
    gains = (0.08, 0.04, 1e-5)
    fast = _FastLoop(plant, spec)
    t = np.arange(0.0, spec.horizon, 1e-3)
    reference = control.step_response(closed_loop(plant, gains), T=t).outputs
    y, final = fast.step(np.array(gains))
    np.testing.assert_allclose(y, reference, atol=1e-9)
    assert final == pytest.approx(float(np.real(closed_loop(plant, gains).dcgain())), rel=1e-9)
    assert final == pytest.approx(1.0, rel=1e-9)  # integral action: no steady-state error
    rise, settling, overshoot = fast_metrics(y, 1e-3, final)
    info = step_metrics(plant, gains)
    assert rise == pytest.approx(info.rise_time, abs=1.5e-3)
    assert settling == pytest.approx(info.settling_time, abs=1.5e-3)
    assert overshoot == pytest.approx(info.overshoot, abs=1e-6)
    # the peak sensitivity against python-control's frequency response of the loop
    w = np.geomspace(0.1, np.pi / 1e-3, 2000)
    loop = control.ss(pid_transfer_function(*gains)) * plant
    s = 1.0 / (1.0 + control.frequency_response(loop, w).complex)
    assert fast.sensitivity(np.array(gains)) == pytest.approx(np.max(np.abs(s)), rel=2e-2)
    assert fast.step(np.array([50.0, 0.0, 0.0])) is None  # far too much gain: unstable, rejected


@pytest.mark.slow
def test_tuned_knee_meets_the_specification_on_both_directions(knee_plants):
    spec = Specification()
    tuned = tune(list(knee_plants.flowing), spec=spec, maxiter=12)
    assert len(tuned.metrics) == 2
    for plant, m in zip(knee_plants.flowing, tuned.metrics):
        again = step_metrics(discretise(plant), tuned.gains)  # python-control's step_info, from scratch
        assert again.rise_time <= 0.3 and again.settling_time <= 0.5 and again.overshoot <= 10.0
        assert m == again
    assert all(g > 0 for g in tuned.gains)


def test_no_pid_meets_the_specification_at_the_closed_valve_hip():
    plant = np.sign(operating_point(design.POINTS[1]).lever_arm[HIP]) * siso(operating_point(design.POINTS[1]), HIP)
    with pytest.raises(ValueError, match="no PID within"):
        tune([plant], maxiter=12)


def test_design_plants_open_the_valve_both_ways_and_damp_the_oil_column():
    speeds = design.walking_speeds()
    assert speeds.shape == (3, 2) and np.all(speeds > 0.3) and np.all(speeds < 3.0)
    plants = design.design_plants(design.POINTS[1], HIP, float(speeds[1, HIP]))
    assert plants.openings[0] > 0 > plants.openings[1]
    for c0 in plants.openings:  # each opening moves the hip at the design speed, its own way
        op = operating_point(design.POINTS[1], opening=(c0, 0.0))
        assert op.piston_velocity[HIP] / op.lever_arm[HIP] == pytest.approx(np.sign(c0) * speeds[1, HIP], rel=1e-6)

    def oil_damping(g) -> float:
        poles = np.asarray(g.poles())
        oil = poles[(poles.imag > 10) & (np.abs(poles) < 2 * np.pi * 25)]
        return float(-oil.real[0] / np.abs(oil[0]))

    closed = oil_damping(plants.closed)
    assert closed < 0.04  # the closed, overlapped valve leaves the hip's oil column nearly undamped
    assert all(oil_damping(p) > 2 * closed for p in plants.flowing)


def test_unsettled_steps_fail_and_bad_input_is_named(knee_plants):
    slow = step_metrics(discretise(knee_plants.flowing[0]), (1e-3, 1e-4, 1e-7))  # far too slow
    assert slow.rise_time > 1.0 and not slow.meets(Specification())
    with pytest.raises(ValueError, match="bounds must be three"):
        tune(list(knee_plants.flowing), bounds=((1e-3, 1.0), (1e-4, 1.0)))
    with pytest.raises(ValueError, match="bounds must be three"):
        tune(list(knee_plants.flowing), bounds=((1e-3, np.inf), (1e-4, 1.0), (1e-7, 1e-2)))
    with pytest.raises(ValueError, match="continuous SISO"):
        tune([discretise(knee_plants.flowing[0])])
    with pytest.raises(ValueError, match="joint must be"):
        design.design_plants(design.POINTS[0], 2, 1.0)
    for speed in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="speed must be"):
            design.design_plants(design.POINTS[0], HIP, speed)
    with pytest.raises(ValueError, match="fully open valve"):
        design.design_plants(design.POINTS[0], HIP, 100.0)


def test_specification_is_validated():
    with pytest.raises(ValueError, match="rise_time"):
        Specification(rise_time=0.0)
    with pytest.raises(ValueError, match="settling_time"):
        Specification(settling_time=5.0, horizon=3.0)
    with pytest.raises(ValueError, match="horizon"):
        Specification(horizon=float("inf"))
    with pytest.raises(ValueError, match="at least one plant"):
        tune([])
