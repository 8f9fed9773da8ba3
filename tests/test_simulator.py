"""The Simulator's API: commands, read-outs, reset, options, holding still."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hyq_mj import CONTROL_TIMESTEP, HydraulicParams, Simulator


def test_step_advances_one_millisecond(sim):
    t0 = sim.time
    sim.step([0.0, 0.0])
    assert sim.time == pytest.approx(t0 + CONTROL_TIMESTEP)
    fine = Simulator(timestep=1e-4, hydraulic_substeps=3)
    fine.step([0.0, 0.0])
    assert fine.time == pytest.approx(1e-3)


@pytest.mark.parametrize("bad", [[math.nan, 0.0], [0.0, math.inf], [0.0, -math.inf]])
def test_non_finite_command_is_a_value_error(sim, bad):
    with pytest.raises(ValueError, match="finite"):
        sim.step(bad)


@pytest.mark.parametrize("bad", [[0.0], [0.0, 0.0, 0.0], "ab", None])
def test_malformed_command_is_a_value_error(sim, bad):
    with pytest.raises(ValueError, match="two numbers"):
        sim.step(bad)


def test_commands_beyond_one_saturate():
    a, b = Simulator(), Simulator()
    for _ in range(100):
        a.step([5.0, -3.0])
        b.step([1.0, -1.0])
    assert np.array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.command, [1.0, -1.0])


def test_readouts_have_documented_shapes_and_units(sim):
    sim.reset(np.radians([-20.0, 70.0]))
    np.testing.assert_allclose(np.degrees(sim.q), [-20.0, 70.0])
    assert sim.dq.shape == (2,) and sim.pressures.shape == (2, 2) and sim.spool.shape == (2,)
    assert sim.cylinder_force.shape == sim.joint_torque.shape == sim.lever_arm.shape == (2,)
    assert 1.6e7 < sim.supply_pressure < 1.8e7  # Pa absolute, at the relief setting
    np.testing.assert_array_equal(sim.polarity, [1.0, -1.0])
    assert np.all(sim.piston_position > 0) and np.all(sim.piston_position < 0.07)


def test_reset_rejects_angles_outside_the_joint_range(sim):
    with pytest.raises(ValueError, match=r"q\[1\] \(knee\).*outside the joint range \[20°, 140°\]"):
        sim.reset([0.0, 0.0])
    with pytest.raises(ValueError, match="pressures"):
        sim.reset(pressures=np.full((2, 2), -1.0))


def test_bad_options_are_clear_errors():
    with pytest.raises(ValueError, match="timestep"):
        Simulator(timestep=3e-4)
    with pytest.raises(ValueError, match="hydraulic_substeps"):
        Simulator(hydraulic_substeps=0)
    with pytest.raises(ValueError, match="unknown scene"):
        Simulator("table")
    with pytest.raises(TypeError, match="HydraulicParams"):
        Simulator(params={"bulk_modulus": 1e9})


def test_zero_command_holds_the_fixed_leg_under_gravity():
    """The overlapped valve is closed: drift under 1° over 2 s."""
    sim = Simulator()
    for posture in ([-30.0, 60.0], [-60.0, 90.0], [0.0, 40.0]):
        sim.reset(np.radians(posture))
        q0 = sim.q
        for _ in range(2000):
            sim.step([0.0, 0.0])
        drift = np.degrees(np.abs(sim.q - q0))
        assert drift.max() < 1.0, f"drift {drift} deg from {posture}"


def test_zero_command_holds_the_leg_standing_on_the_slider():
    """The reset preloads the foot spring with the weight: the trunk settles by millimetres, the joints hold."""
    sim = Simulator("slider")
    sim.reset(np.radians([-30.0, 60.0]))
    z0, q0 = sim.data.qpos[sim.index.slider_qpos], sim.q
    for _ in range(500):
        sim.step([0.0, 0.0])
    assert abs(sim.data.qpos[sim.index.slider_qpos] - z0) < 0.006  # m: contact and spring settle
    assert np.degrees(np.abs(sim.q - q0)).max() < 0.5


def test_bad_arguments_name_the_problem():
    with pytest.raises(TypeError, match="scene must be a scene name"):
        Simulator(HydraulicParams())
    with pytest.raises(ValueError, match="timestep must be a number"):
        Simulator(timestep="0.001")
    with pytest.raises(ValueError, match="hydraulic_substeps"):
        Simulator(hydraulic_substeps=True)
    assert Simulator(hydraulic_substeps=np.int64(2)).engine.n_sub == 2
    sim = Simulator()
    with pytest.raises(ValueError, match="two numbers"):
        sim.step("12")
    with pytest.raises(ValueError, match=r"pressures must be finite numbers of shape \(2, 2\)"):
        sim.reset(pressures="abc")


def test_a_refused_reset_changes_nothing():
    """Every argument is checked before anything changes: a bad q leaves MuJoCo and the hydraulics as they were."""
    sim = Simulator()
    sim.reset(np.radians([-20.0, 70.0]))
    for _ in range(200):
        sim.step([0.4, -0.3])
    before = (sim.q, sim.dq, sim.pressures, sim.supply_pressure, sim.time, sim.spool)
    for bad in (dict(q=[10.0, 10.0]), dict(dq=[1e6, 0.0]), dict(pressures=np.full((2, 2), 1e9)),
                dict(q=np.radians([-20.0, 70.0]), pressures=np.full((2, 2), -1.0)), dict(spool=[3.0, 0.0])):
        with pytest.raises(ValueError):
            sim.reset(**bad)
        after = (sim.q, sim.dq, sim.pressures, sim.supply_pressure, sim.time, sim.spool)
        for a, b in zip(before, after):
            np.testing.assert_array_equal(a, b)
    sim.step([0.0, 0.0])  # and the next step starts from where it was: no chamber above the supply
    assert sim.pressures.max() < sim.supply_pressure + 1e5  # the old bug: 44.7 MPa


@pytest.mark.parametrize("u", [[True, False], np.array([True, False]), [np.bool_(True), 0.0]])
def test_boolean_commands_are_refused(u):
    with pytest.raises(ValueError, match="two numbers"):
        Simulator().step(u)


def test_a_blown_up_simulation_is_an_error_naming_time_joint_and_quantity():
    from hyq_mj.engine import BlowUpError
    from hyq_mj.engine.engine import Engine

    engine = Engine()
    engine.reset()
    engine.state[0, 2] = np.nan  # the hip's chamber A pressure diverged
    with pytest.raises(BlowUpError, match=r"blew up at t = 0.001 s: hip chamber A pressure = nan Pa"):
        engine.step([0.0, 0.0])
    sim = Simulator()
    sim.data.qvel[sim.index.dof[1]] = 1e12  # MuJoCo's own check: a bad velocity resets the data and warns
    with pytest.raises(BlowUpError, match="MuJoCo warned mjWARN_BADQVEL"):
        for _ in range(3):
            sim.step([0.0, 0.0])


def test_params_reach_mujoco():
    p = HydraulicParams()
    stiff = Simulator(params=type(p)(friction=type(p.friction)(viscous=900.0)))
    assert stiff.model.tendon_damping[stiff.index.tendon] == pytest.approx([900.0, 900.0])


def test_stroke_must_match_the_model():
    p = HydraulicParams()
    with pytest.raises(ValueError, match="stroke"):
        Simulator(params=type(p)(cylinder=type(p.cylinder)(stroke=0.1)))


def test_an_oil_column_too_stiff_for_the_step_is_refused_naming_a_step_that_serves():
    from hyq_mj import CylinderParams, FluidParams

    with pytest.raises(ValueError, match=r"FluidParams.bulk_modulus must lie in \[1e6, 2.5e9\] Pa"):
        FluidParams(bulk_modulus=1e11)
    stiff = HydraulicParams(fluid=FluidParams(bulk_modulus=2.5e9),
                            cylinder=CylinderParams(hose_length=0.0, dead_volume=1e-8))
    with pytest.raises(ValueError, match=r"oil column oscillates at \d+ Hz: too stiff for a 1 ms step .* use "
                                         r"timestep=0.000333 \(1 ms / 3\)"):
        Simulator(params=stiff)
    sim = Simulator(params=stiff, timestep=1e-3 / 3)
    for _ in range(50):
        sim.step([0.3, -0.3])
    assert np.all(np.isfinite(sim.pressures))
