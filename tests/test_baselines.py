"""The baselines of the side-by-side comparison: the actuator network runs in MuJoCo, learns its force, and refuses
bad input in one line; the horizon errors of a physics model come out finite."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hyq_mj.baselines import actuator_net as an
from hyq_mj.baselines import compare as C
from hyq_mj.blind.synth import Synthesis, synthesise

SMALL = an.NetOptions(lags=(0, 1, 3, 10), hidden=(16,), max_iter=40, max_samples=3000, seed=1)


@pytest.fixture(scope="module")
def recording():
    return synthesise(Synthesis(excitation="chirp", duration=2.0, fine=False, seed=3, controller="p"))


@pytest.fixture(scope="module")
def net(recording):
    return an.train([recording], options=SMALL)


def test_the_network_runs_inside_mujoco_and_returns_finite_angles(recording, net):
    starts = np.array([40, 400, 900])
    steps = 150
    past = an.start_history(recording, starts, net.options.depth)
    commands = np.stack([recording.u[s + 1 : s + 1 + steps] for s in starts])
    q = an.simulate(net, past[:, -1, 2:4], past[:, -1, 4:6], past, commands)
    assert q.shape == (3, steps, 2)
    assert np.all(np.isfinite(q))
    # it moves from where it started and stays in the joints' neighbourhood
    assert np.all(np.abs(q[:, 0] - past[:, -1, 2:4]) < 0.05)
    assert np.all(np.abs(q) < np.pi)


def test_the_network_reproduces_its_training_force_better_than_a_constant(recording, net):
    x, index = an.features(recording, net.options.lags)
    force = an.cylinder_forces(recording)[index]
    rms = np.sqrt(np.mean((net.predict(x) - force) ** 2, axis=0))
    constant = force.std(axis=0)  # the best constant predictor's RMS error
    assert np.all(rms < 0.5 * constant), (rms, constant)
    assert net.train_rmse.shape == (2,)


def test_a_recording_without_pressures_is_a_one_line_error(recording):
    bare = dataclasses.replace(recording, pressures=None, supply_pressure=None)
    with pytest.raises(ValueError, match="recording 0 has no chamber pressures") as caught:
        an.train([bare], options=SMALL)
    assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="no chamber pressures"):
        an.cylinder_forces(bare)


def test_bad_options_and_short_recordings_are_one_line_errors(recording):
    with pytest.raises(ValueError, match="lags must be whole numbers"):
        an.NetOptions(lags=(0, -1))
    with pytest.raises(ValueError, match="activation"):
        an.NetOptions(activation="softsign")
    with pytest.raises(ValueError, match="horizons"):
        C.HorizonOptions(horizons=(0.0,))
    with pytest.raises(ValueError, match="fraction"):
        C.sliced(recording, 0.0)
    short = C.sliced(recording, 0.01)
    with pytest.raises(ValueError, match="samples: the network needs more"):
        an.train([short], options=SMALL)
    with pytest.raises(ValueError, match="horizon"):
        C.start_samples(short, C.HorizonOptions(horizons=(0.5,)))


def test_horizon_errors_of_the_nominal_model_and_the_network_are_finite(recording, net):
    options = C.HorizonOptions(horizons=(0.05, 0.2), spacing=0.5)
    nominal = C.horizon_errors(recording, C.PhysicsModel("nominal"), options=options)
    learned = C.horizon_errors(recording, C.NetworkModel("net", net), options=options)
    for result in (nominal, learned):
        assert result.errors.shape == (result.starts.size, 2)
        assert np.all(np.isfinite(result.mean)) and result.failed == 0
    # the nominal model is the truth of this recording (at the model's own step): its error is at the sensors' level
    assert nominal.mean[1] < 0.01
    np.testing.assert_array_equal(nominal.starts, learned.starts)


def test_a_known_condition_merges_into_the_effects():
    from hyq_mj.engine import effects as fx

    merged = C.with_condition((fx.PayloadMass(mass=0.1),), (fx.PayloadMass(mass=2.0),))
    assert len(merged) == 1 and merged[0].mass == pytest.approx(2.1)
    assert C.with_condition((), (fx.SupplyDroop(pump_flow=0.5),)) == (fx.SupplyDroop(pump_flow=0.5),)


def test_the_recorded_forces_applied_in_mujoco_reproduce_the_recorded_angles(recording):
    # the path the network drives, without the network: what it would give with a perfect force prediction
    starts = np.array([100, 600, 1200])
    steps = 500
    x, _, _ = C.measured_states(recording, starts)
    forces = an.cylinder_forces(recording)
    q = an.apply_forces(x[:, 0:2], x[:, 2:4], np.stack([forces[s : s + steps] for s in starts]))
    measured = np.stack([recording.q[s + 1 : s + 1 + steps] for s in starts])
    rms = np.sqrt(np.mean((q - measured) ** 2, axis=(1, 2)))
    held = an.apply_forces(x[:, 0:2], x[:, 2:4], np.repeat(forces[starts][:, None], steps, axis=1))
    held_rms = np.sqrt(np.mean((held - measured) ** 2, axis=(1, 2)))
    assert np.all(rms < 0.03), rms  # an open loop under forces integrates their noise: a few hundredths of a rad
    assert np.all(rms < 0.2 * held_rms), (rms, held_rms)


def test_the_recorded_forces_floor_is_below_a_centimetre_of_angle(recording):
    options = C.HorizonOptions(horizons=(0.2,), spacing=0.5)
    floor = C.horizon_errors(recording, C.RecordedForces(), options=options)
    assert floor.failed == 0 and floor.mean[0] < 0.01
