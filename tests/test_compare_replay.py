"""The multiple-shooting replay: a recording made by the simulator, with encoder quantisation and pressure noise,
replays at its noise floor; the fitted start states are what gets it there; restarts in mid-motion are exact."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from hyq_mj.compare.locate import locate
from hyq_mj.compare.replay import closed_loop_replay, free_run, nrmse, replay
from hyq_mj.compare.signals import spool_history
from hyq_mj.compare.simulate import make_engine
from hyq_mj.compare.synthetic import pid_gains_volts, simulated, with_sensor_noise, write_csv
from hyq_mj.compare.windows import Windows
from hyq_mj.engine.restart import restart
from hyq_mj.engine.rollout import InitialState, rollout
from hyq_mj.recordings import Recording, load, noise_floor

STEP = 2 * np.pi / 80000


@pytest.fixture(scope="module")
def pid_csv(tmp_path_factory):
    """A closed-loop PID run as ``python -m hyq_mj.run`` writes it, with quantised angles and 20 kPa of pressure
    noise."""
    return write_csv(simulated(excitation="pid", duration=3.0, seed=1), tmp_path_factory.mktemp("rec") / "pid.csv")


@pytest.fixture(scope="module")
def pulses() -> Recording:
    return simulated(excitation="pulses", duration=3.0, seed=3)


def _ratios(rep) -> dict[str, float]:
    floor = rep.observations.floor
    return {n: v / floor.channel(n).nrmse for n, v in rep.nrmse().items()}


@pytest.mark.parametrize("which", ["pid", "pulses"])
def test_a_simulated_recording_with_sensor_noise_replays_at_the_noise_floor(which, pid_csv, pulses):
    recording = load(pid_csv) if which == "pid" else pulses
    rep = replay(recording)
    ratios = _ratios(rep)
    assert max(ratios.values()) <= 1.2, ratios
    assert min(ratios.values()) >= 0.8, ratios  # at the floor, not below it: the evaluated samples were not fitted
    location = locate(rep)
    assert location.flagged == [], [(w.start, w.channels, w.equations) for w in location.flagged]
    assert location.findings == []


def test_a_csv_that_python_m_hyq_mj_run_wrote_with_sensor_noise_added_replays_at_the_noise_floor(tmp_path):
    subprocess.run([sys.executable, "-m", "hyq_mj.run", "--cycles", "1", "--controller", "pid", "--quiet", "--out",
                    str(tmp_path / "run")], check=True, capture_output=True, timeout=300)
    recording = with_sensor_noise(load(tmp_path / "run" / "pid.csv"), seed=2)
    rep = replay(recording)
    ratios = _ratios(rep)
    assert max(ratios.values()) <= 1.2, ratios
    assert locate(rep).flagged == []


def test_restarting_from_the_samples_leaves_the_angles_far_above_the_floor_and_the_fit_does_not(pulses):
    floor = noise_floor(pulses)
    raw = _ratios(replay(pulses, start="raw", floor=floor))
    smooth = _ratios(replay(pulses, start="smooth", floor=floor))
    assert min(raw["q_hip"], raw["q_knee"]) > 3.0, raw
    assert min(smooth["q_hip"], smooth["q_knee"]) > 3.0, smooth


def test_windows_tile_the_recording_after_the_first_head():
    wins = Windows.plan(1000, length=250, head=200, tail=5)
    covered = np.concatenate([np.arange(1000)[wins.evaluated(k)] for k in range(len(wins))])
    np.testing.assert_array_equal(covered, np.arange(201, 1000))
    assert wins.steps == 455 and wins.commands(np.zeros((1000, 2))).shape == (len(wins), 455, 2)
    with pytest.raises(ValueError, match="too short"):
        Windows.plan(100, length=250, head=200)


def test_a_restart_in_mid_motion_follows_the_run_it_was_cut_from():
    u = np.zeros((600, 2))
    u[50:200, 0], u[100:260, 1] = 0.29, -0.27
    truth = rollout(u, initial=InitialState(q=np.radians([-30.0, 60.0])))
    z, zd = spool_history(u, make_engine("fixed", 1, None, ()).rows[0].params.valves)
    starts = np.array([120, 180, 240])
    engine = make_engine("fixed", starts.size, None, ())
    restart(engine, q=truth.q[0, starts], dq=truth.dq[0, starts], pressures=truth.pressures[0, starts],
            spool=z[starts], spool_velocity=zd[starts], supply_pressure=truth.supply_pressure[0, starts])
    again = rollout(np.stack([u[s + 1 : s + 301] for s in starts]), engine=engine, reset=False)
    for i, s in enumerate(starts):
        np.testing.assert_allclose(again.spool[i], truth.spool[0, s + 1 : s + 301], atol=1e-12)
        assert np.max(np.abs(again.q[i] - truth.q[0, s + 1 : s + 301])) < STEP
        assert np.max(np.abs(again.pressures[i] - truth.pressures[0, s + 1 : s + 301])) < 1e4


def test_without_pressure_sensors_the_replay_guesses_them_and_checks_no_equation(pulses):
    angles_only = Recording(time=pulses.time, u=pulses.u, q=pulses.q, metadata=pulses.metadata)
    rep = replay(angles_only)
    assert rep.observations.names == ("q_hip", "q_knee")
    assert np.all(np.isfinite(rep.starts.x[:, 4:8])) and np.all(rep.starts.x[:, 4:8] > 0)
    location = locate(rep)
    assert location.equation_names == () and location.delay is None
    assert max(_ratios(rep).values()) < 3.0


def test_the_free_run_and_the_closed_loop_replay_predict_the_whole_recording(pid_csv, pulses):
    recording = load(pid_csv, columns={"metadata": {"scene": "fixed", "controller": "pid",
                                                    "gains": pid_gains_volts()}})
    rep = replay(recording)
    for prediction in (free_run(recording, start=rep.starts.x[0]), closed_loop_replay(recording,
                                                                                     start=rep.starts.x[0])):
        assert prediction.mask[1:].all() and not prediction.mask[0]
        ratios = nrmse(rep.observations, prediction)
        assert all(np.isfinite(v) for v in ratios.values())
    with pytest.raises(ValueError, match="metadata.controller"):
        closed_loop_replay(pulses)
