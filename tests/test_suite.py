"""Every registered task in the manner of dm_control's suite_test, and the environments against the Simulator."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj import Simulator, suite
from hyq_mj.experiment import walking
from hyq_mj.suite import policies


def _random_rollout(domain: str, task: str, seed: int, steps: int):
    env = suite.load(domain, task, task_kwargs={"random": seed})
    rng = np.random.default_rng(seed)
    spec = env.action_spec()
    ts = env.reset()
    observations = [ts.observation]
    for _ in range(steps):
        ts = env.step(rng.uniform(spec.minimum, spec.maximum, spec.shape))
        observations.append(ts.observation)
    return env, observations


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_observations_match_the_spec_and_are_finite(domain, task):
    env, observations = _random_rollout(domain, task, seed=1, steps=1000)
    spec = env.observation_spec()
    for obs in observations:
        assert set(obs) == set(spec)
        for name, value in obs.items():
            spec[name].validate(value)
            assert np.all(np.isfinite(value)), name


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_rewards_lie_in_zero_one(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 3})
    rng = np.random.default_rng(3)
    env.reset()
    for _ in range(300):
        ts = env.step(rng.uniform(-1, 1, 2))
        assert 0.0 <= ts.reward <= 1.0


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_same_seed_same_trajectory(domain, task):
    _, a = _random_rollout(domain, task, seed=4, steps=200)
    _, b = _random_rollout(domain, task, seed=4, steps=200)
    for x, y in zip(a, b):
        for name in x:
            np.testing.assert_array_equal(x[name], y[name])


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_five_seconds_of_random_actions_raise_no_warning(domain, task):
    env, _ = _random_rollout(domain, task, seed=2, steps=5000)
    assert all(w.number == 0 for w in env.physics.data.warning)


def test_environment_reproduces_the_simulator():
    env = suite.load("hyq_leg", "track_walk", task_kwargs={"random": 0})
    ts = env.reset()
    sim = Simulator()
    sim.reset(ts.observation["joint_angles"])
    rng = np.random.default_rng(0)
    for _ in range(500):
        u = rng.uniform(-0.5, 0.5, 2)
        ts = env.step(u)
        sim.step(u)
        np.testing.assert_allclose(ts.observation["joint_angles"], sim.q, atol=1e-9, rtol=0)
        np.testing.assert_allclose(ts.observation["chamber_pressures"], sim.pressures.ravel(), atol=1e-9, rtol=0)


def test_gain_scheduled_policy_tracks_as_in_the_experiment():
    env = suite.load("hyq_leg", "track_walk", task_kwargs={"random": 0})
    policy = policies.gain_scheduled(env)
    ts = env.reset()
    errors = []
    for _ in range(4000):
        ts = env.step(policy(ts))
        errors.append(ts.observation["reference"] - ts.observation["joint_angles"])
    reference = walking("gain_scheduled")
    np.testing.assert_allclose(np.array(errors), reference.error, atol=1e-9, rtol=0)


def test_control_timestep_must_be_a_multiple_of_one_millisecond():
    with pytest.raises(ValueError, match="whole multiple of 1 ms"):
        suite.load("hyq_leg", "hold", environment_kwargs={"control_timestep": 0.0015})
    env = suite.load("hyq_leg", "hold", environment_kwargs={"control_timestep": 0.004})
    env.reset()
    ts = env.step(np.zeros(2))
    assert env.physics.data.time == pytest.approx(0.004)
    assert np.isfinite(ts.reward)


def test_unknown_names_are_clear_errors():
    with pytest.raises(ValueError, match="unknown domain 'cartpole'"):
        suite.load("cartpole", "balance")
    with pytest.raises(ValueError, match="unknown task 'run'.*hold"):
        suite.load("hyq_leg", "run")
    with pytest.raises(ValueError, match="no joint reference"):
        policies.pid(suite.load("hyq_leg", "stand"))
    with pytest.raises(ValueError, match="target must be two joint angles"):
        suite.load("hyq_leg", "hold", task_kwargs={"target": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="height must be a trunk height"):
        suite.load("hyq_leg", "stand", task_kwargs={"height": 5.0})
    with pytest.raises(TypeError, match="CycloidGait"):
        suite.load("hyq_leg", "track_walk", task_kwargs={"gait": 3})
    with pytest.raises(ValueError, match="not n_sub_steps"):
        suite.load("hyq_leg", "hold", environment_kwargs={"n_sub_steps": 2})


def test_policies_use_the_environment_control_step():
    env = suite.load("hyq_leg", "hold", environment_kwargs={"control_timestep": 0.004})
    assert policies.pid(env).controller.pid.sample_time == pytest.approx(0.004)
