"""Every registered task in the manner of dm_control's suite_test, the tasks' goals and disturbances, the shipped
policies against a zero and a random action, and the environments against the Simulator."""

from __future__ import annotations

import functools

import dm_env
import numpy as np
import pytest
from dm_env import specs

from hyq_mj import Simulator, suite
from hyq_mj.experiments.tracking import walking
from hyq_mj.suite import policies
from hyq_mj.experiments.gait import forward_kinematics

SEEDS = (0, 1, 2)
# The shipped policies beat both a zero and a random action by at least this much mean reward per episode; over
# seeds 0-19 the smallest gap was 0.43 on hold, 0.39 on track_walk and 0.29 on stand (README).
MARGIN = 0.2
TIME_LIMIT = {"hold": 6.0, "track_walk": 4.0, "stand": 6.0}  # s


def _random_rollout(domain: str, task: str, seed: int, steps: int):
    env = suite.load(domain, task, task_kwargs={"random": seed})
    rng = np.random.default_rng(seed)
    spec = env.action_spec()
    ts = env.reset()
    steps_ = [ts]
    for _ in range(steps):
        ts = env.step(rng.uniform(spec.minimum, spec.maximum))
        steps_.append(ts)
    return env, steps_


@functools.lru_cache(maxsize=None)
def _mean_reward(task: str, seed: int, policy: str) -> float:
    """Mean reward of one full episode of ``task`` (seed ``seed``) under ``policy``."""
    env = suite.load("hyq_leg", task, task_kwargs={"random": seed})
    spec = env.action_spec()
    rng = np.random.default_rng(seed)
    act = {
        "zero": lambda ts: np.zeros(spec.shape),
        "random": lambda ts: rng.uniform(spec.minimum, spec.maximum),
        "pid": policies.classic(env),
        "gain_scheduled": policies.gain_scheduled(env),
    }[policy]
    ts = env.reset()
    total, n = 0.0, 0
    while not ts.last():
        ts = env.step(act(ts))
        total += ts.reward
        n += 1
    return total / n


def _deterministic(task: str, seed: int) -> int:
    """The seed that decides ``task``'s episode: track_walk draws nothing, so all its seeds share one episode."""
    return 0 if task == "track_walk" else seed


# --- dm_control suite_test ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_action_spec_is_two_bounded_valve_commands(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    spec = env.action_spec()
    assert isinstance(spec, specs.BoundedArray)
    assert spec.shape == (2,) and spec.dtype == np.float64
    assert np.shape(spec.minimum) == (2,) and np.shape(spec.maximum) == (2,)
    np.testing.assert_array_equal(spec.minimum, [-1.0, -1.0])
    np.testing.assert_array_equal(spec.maximum, [1.0, 1.0])
    action = np.random.default_rng(0).uniform(spec.minimum, spec.maximum)
    assert action.shape == (2,)
    spec.validate(action)


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_observations_match_the_spec_and_are_finite(domain, task):
    env, steps = _random_rollout(domain, task, seed=1, steps=1000)
    spec = env.observation_spec()
    assert list(steps[0].observation) == list(spec)
    for ts in steps:
        for name, value in ts.observation.items():
            spec[name].validate(value)
            assert np.all(np.isfinite(value)), name


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_the_observation_spec_is_known_before_the_first_reset(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    spec = env.observation_spec()
    for name, value in env.reset().observation.items():
        spec[name].validate(value)


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_rewards_and_discounts_and_the_episode_end(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 3}, environment_kwargs={"control_timestep": 0.004})
    rng = np.random.default_rng(3)
    ts = env.reset()
    assert ts.first() and ts.reward is None and ts.discount is None
    n = 0
    while not ts.last():
        ts = env.step(rng.uniform(-1, 1, 2))
        n += 1
        assert 0.0 <= ts.reward <= 1.0
        assert ts.discount == 1.0
    assert n == round(TIME_LIMIT[task] / 0.004)
    assert env.step(np.zeros(2)).first()  # the step after the last starts a new episode


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_same_seed_same_episode(domain, task):
    _, a = _random_rollout(domain, task, seed=4, steps=2500)  # across a target change at 2 s
    _, b = _random_rollout(domain, task, seed=4, steps=2500)
    for x, y in zip(a, b):
        assert x.reward == y.reward
        for name in x.observation:
            np.testing.assert_array_equal(x.observation[name], y.observation[name])


@pytest.mark.parametrize("task, key", [("hold", "target"), ("stand", "target_height")])
def test_seeds_and_episodes_draw_new_goals(task, key):
    goals = []
    for seed in (0, 1):
        env = suite.load("hyq_leg", task, task_kwargs={"random": seed})
        goals += [env.reset().observation[key].copy(), env.reset().observation[key].copy()]
    for i in range(len(goals)):
        for j in range(i):
            assert not np.allclose(goals[i], goals[j])


@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_five_seconds_of_random_actions_raise_no_warning(domain, task):
    env, _ = _random_rollout(domain, task, seed=2, steps=5000)
    assert all(w.number == 0 for w in env.physics.data.warning)


# --- the tasks need a controller ---------------------------------------------------------------------------------
@pytest.mark.parametrize("policy", ["pid", "gain_scheduled"])
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("domain, task", suite.ALL_TASKS)
def test_shipped_policies_beat_a_zero_and_a_random_action(domain, task, seed, policy):
    shipped = _mean_reward(task, _deterministic(task, seed), policy)
    zero = _mean_reward(task, _deterministic(task, seed), "zero")
    random = _mean_reward(task, seed, "random")
    assert shipped >= max(zero, random) + MARGIN, (shipped, zero, random)
    assert shipped >= 0.5


def test_shipped_is_the_gain_scheduled_pid():
    env = suite.load("hyq_leg", "stand", task_kwargs={"random": 0})
    policy = policies.shipped(env)
    assert isinstance(policy, policies.ControllerPolicy)
    assert policy.controller.scheduler is not None
    assert isinstance(policy.reference, policies.StandReference)


def _hold_episode(seed: int, steps: int = 6000):
    env = suite.load("hyq_leg", "hold", task_kwargs={"random": seed})
    ts = env.reset()
    start = ts.observation["joint_angles"].copy()
    targets, pushes = [ts.observation["target"].copy()], []
    for _ in range(steps):
        env.task.before_step(np.zeros(2), env.physics)  # as env.step does: the push of the coming step
        pushes.append(env.physics.data.xfrc_applied.copy())
        ts = env.step(np.zeros(2))
        targets.append(ts.observation["target"].copy())
    return env, start, np.array(targets), np.array(pushes)


def test_hold_moves_its_target_every_two_seconds_by_ten_to_25_degrees():
    env, start, targets, _ = _hold_episode(seed=5)
    box = env.task.box
    changes = np.flatnonzero(np.any(np.diff(targets, axis=0) != 0, axis=1)) + 1  # indices into targets (ms)
    np.testing.assert_array_equal(changes, [2000, 4000, 6000])  # observed after the step that reaches 2, 4, 6 s
    for previous, target in [(start, targets[0]), (targets[0], targets[2000]), (targets[2000], targets[4000])]:
        step = np.abs(target - previous)
        assert np.all(step >= np.radians(10.0) - 1e-12) and np.all(step <= np.radians(25.0) + 1e-12)
        assert np.all(target >= box[:, 0]) and np.all(target <= box[:, 1])


def test_hold_pushes_the_foot_once_per_period_and_carries_a_payload():
    env, _, _, pushes = _hold_episode(seed=6)
    foot = env.physics.foot_body
    force = pushes[:, foot, :3]
    others = np.delete(pushes, foot, axis=1)
    assert not np.any(others) and not np.any(pushes[:, foot, 3:])
    pushing = np.any(force != 0, axis=1)
    starts = np.flatnonzero(np.diff(pushing.astype(int)) == 1) + 1
    assert len(starts) == 3
    for k, t0 in enumerate(starts):
        assert 2000 * k + 500 <= t0 <= 2000 * k + 1800
        assert np.all(pushing[t0:t0 + 100]) and not pushing[t0 + 100]
        assert 20.0 <= abs(force[t0, 0]) <= 60.0 and force[t0, 1] == force[t0, 2] == 0.0
    payload = env.physics.payload()
    assert 0.0 <= payload[foot] <= 2.0 and payload[foot] > 0
    assert np.count_nonzero(payload) == 1
    # a new episode draws a new payload on the nominal masses
    env.reset()
    again = env.physics.payload()
    assert np.count_nonzero(again) == 1 and again[foot] != payload[foot]


def test_the_payload_weighs_on_the_leg():
    # the same episode with the payload range pinned to 0 and to 2 kg: the loaded leg sags under a zero action
    q = {}
    for mass in (0.0, 2.0):
        env = suite.load("hyq_leg", "hold", task_kwargs={"random": 0, "payload": (mass, mass), "push": (0.0, 0.0)})
        ts = env.reset()
        start = ts.observation["joint_angles"].copy()
        for _ in range(300):
            ts = env.step(np.zeros(2))
        q[mass] = ts.observation["joint_angles"] - start
    assert np.max(np.abs(q[0.0])) < np.radians(0.05)
    assert np.max(np.abs(q[2.0] - q[0.0])) > np.radians(0.2)


def test_stand_moves_its_height_target_and_loads_the_trunk():
    env = suite.load("hyq_leg", "stand", task_kwargs={"random": 7})
    ts = env.reset()
    heights = [float(ts.observation["trunk_height"][0])]
    targets = [float(ts.observation["target_height"][0])]
    trunk = env.physics.trunk_body
    pushed = []
    for _ in range(6000):
        ts = env.step(np.zeros(2))
        targets.append(float(ts.observation["target_height"][0]))
        pushed.append(np.any(env.physics.data.xfrc_applied[trunk, :3] != 0))
    changes = np.flatnonzero(np.diff(targets)) + 1
    np.testing.assert_array_equal(changes, [2000, 4000, 6000])
    previous = np.clip(heights[0], 0.36, 0.59)
    for t in (0, 2000, 4000):
        assert 0.07 - 1e-12 <= abs(targets[t] - previous) <= 0.11 + 1e-12
        assert 0.36 <= targets[t] <= 0.59
        previous = targets[t]
    assert 0.0 < env.physics.payload()[trunk] <= 5.0
    assert np.count_nonzero(np.diff(np.array(pushed, dtype=int)) == 1) == 3


def test_stand_reference_puts_the_foot_under_the_hip_at_the_target_depth():
    env = suite.load("hyq_leg", "stand", task_kwargs={"random": 0})
    reference = policies.StandReference()
    ts = env.reset()
    x, z = forward_kinematics(reference(ts))
    assert abs(x) < 1e-12
    assert z == pytest.approx(-(ts.observation["target_height"][0] - reference.offset))
    assert 0.0 < reference.offset < 0.03  # the foot's radius less the spring's compression, and the hip's place


# --- the environments against the simulator and the experiment -------------------------------------------------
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


# --- options and errors ------------------------------------------------------------------------------------------
def test_control_timestep_must_be_a_multiple_of_one_millisecond():
    with pytest.raises(ValueError, match="whole multiple of 1 ms"):
        suite.load("hyq_leg", "hold", environment_kwargs={"control_timestep": 0.0015})
    env = suite.load("hyq_leg", "hold", environment_kwargs={"control_timestep": 0.004})
    env.reset()
    ts = env.step(np.zeros(2))
    assert env.physics.data.time == pytest.approx(0.004)
    assert np.isfinite(ts.reward)


def test_unknown_names_and_bad_options_are_clear_errors():
    with pytest.raises(ValueError, match="unknown domain 'cartpole'"):
        suite.load("cartpole", "balance")
    with pytest.raises(ValueError, match="unknown task 'run'.*hold"):
        suite.load("hyq_leg", "run")
    with pytest.raises(ValueError, match="box must be"):
        suite.load("hyq_leg", "hold", task_kwargs={"box": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="change must be an interval"):
        suite.load("hyq_leg", "hold", task_kwargs={"change": (0.1, 1.0)})
    with pytest.raises(ValueError, match="payload must be an interval"):
        suite.load("hyq_leg", "hold", task_kwargs={"payload": (-1.0, 1.0)})
    with pytest.raises(ValueError, match="heights must be an interval"):
        suite.load("hyq_leg", "stand", task_kwargs={"heights": (0.2, 5.0)})
    with pytest.raises(ValueError, match="period must be a number"):
        suite.load("hyq_leg", "stand", task_kwargs={"period": 0.0})
    with pytest.raises(TypeError, match="CycloidGait"):
        suite.load("hyq_leg", "track_walk", task_kwargs={"gait": 3})
    with pytest.raises(ValueError, match="not n_sub_steps"):
        suite.load("hyq_leg", "hold", environment_kwargs={"n_sub_steps": 2})
    env = suite.load("hyq_leg", "hold")
    with pytest.raises(ValueError, match="fixed scene has no trunk"):
        env.physics.trunk_body
    with pytest.raises(ValueError, match="payload mass"):
        env.physics.set_payload(env.physics.foot_body, -1.0)


def test_a_policy_needs_a_reference():
    class NoReference:
        def observation_spec(self):
            return {"joint_angles": specs.Array((2,), np.float64)}

    with pytest.raises(ValueError, match="no joint reference"):
        policies.task_reference(NoReference())


def test_policies_use_the_environment_control_step():
    env = suite.load("hyq_leg", "hold", environment_kwargs={"control_timestep": 0.004})
    assert policies.classic(env).controller.pid.sample_time == pytest.approx(0.004)


def test_policies_reset_on_the_first_step():
    env = suite.load("hyq_leg", "hold", task_kwargs={"random": 0})
    policy = policies.classic(env)
    ts = env.reset()
    first = policy(ts)
    for _ in range(200):
        ts = env.step(policy(ts))
    ts = env.reset()
    env2 = suite.load("hyq_leg", "hold", task_kwargs={"random": 0})
    policy2 = policies.classic(env2)
    env2.reset()
    ts2 = env2.reset()  # the same second episode from a fresh policy
    np.testing.assert_array_equal(policy(ts), policy2(ts2))
    assert isinstance(ts, dm_env.TimeStep) and first.shape == (2,)
