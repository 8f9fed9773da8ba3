"""The paper's experiment: the default run against Table 3, and ``python -m hyq_mj.run`` end to end."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hyq_mj.control.paper import TABLE_3
from hyq_mj.experiments.tracking import walking


@pytest.fixture(scope="module")
def runs():
    return {name: walking(name) for name in ("pid", "gain_scheduled")}


@pytest.mark.parametrize("controller", ["pid", "gain_scheduled"])
@pytest.mark.parametrize("joint", ["hip", "knee"])
def test_paper_gains_track_within_a_factor_of_two_of_table_3(runs, controller, joint):
    m = runs[controller].metrics[joint]
    for key in ("IAE", "ISE"):
        ratio = getattr(m, key) / TABLE_3[controller][joint][key]
        assert 0.5 <= ratio <= 2.0, f"{controller} {joint} {key}: {getattr(m, key):.2f} vs {TABLE_3[controller][joint][key]}"


def test_metrics_cover_exactly_one_period(runs):
    from hyq_mj.experiments.metrics import criteria

    run = runs["pid"]
    t = np.concatenate([[0.0], run.time])
    e = np.concatenate([[0.0], run.error[:, 0]])
    window = t >= t[-1] - run.period - 1e-9
    assert t[window][-1] - t[window][0] == pytest.approx(run.period)
    assert run.metrics["hip"].IAE == pytest.approx(criteria(t[window], e[window]).IAE)


def test_windows_longer_than_the_run_are_an_error():
    from hyq_mj.experiments.tracking import sine_tracking

    with pytest.raises(ValueError, match="window <= duration"):
        sine_tracking(duration=1.5)


def test_at_most_two_switches_per_border_and_no_chatter(runs):
    gs = runs["gain_scheduled"]
    assert gs.switches.max() <= 2 and gs.switches.sum() > 0
    for run in runs.values():
        window = run.time > run.time[-1] - run.period
        for j in range(2):
            u = run.command[window, j]
            signs = np.sign(u[np.abs(u) > 0.01])
            assert np.count_nonzero(np.diff(signs)) <= 8  # a few reversals per cycle, not a buzz


@pytest.mark.slow
def test_run_writes_metrics_figures_and_series(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "hyq_mj.run", "--out", str(out), "--cycles", "1", "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "IAE" in done.stdout and "17.69" in done.stdout  # the table, with the paper's numbers beside
    doc = json.loads((out / "metrics.json").read_text())
    for name in ("pid", "gain_scheduled"):
        for joint in ("hip", "knee"):
            assert set(doc[name][joint]) == {"IE", "IAE", "ISE", "RMS", "max"}
            assert all(math.isfinite(v) for v in doc[name][joint].values())
    assert doc["units"]["ISE"] == "deg²·s"
    assert f"{doc['pid']['hip']['IAE']:11.2f}" in done.stdout  # the simulated values are the ones printed
    assert set(doc["switches_per_cycle"]) == {"hip", "knee"}
    for png in ("fig5_walking_cycle.png", "fig8_sine_tracking.png", "fig9_pid_vs_gain_scheduling.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    series = np.loadtxt(out / "pid.csv", delimiter=",", skiprows=1)
    header = (out / "pid.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["time_s", "ref_hip_rad", "ref_knee_rad", "q_hip_rad", "q_knee_rad"]
    assert series.shape == (2000, 12) and np.all(np.isfinite(series))
    # an existing run is never overwritten
    before = (out / "metrics.json").read_bytes()
    again = subprocess.run([sys.executable, "-m", "hyq_mj.run", "--out", str(out), "--quiet"],
                           capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "nothing is overwritten" in again.stderr
    assert (out / "metrics.json").read_bytes() == before


@pytest.mark.slow
def test_custom_gains_and_bad_gain_files(tmp_path):
    gains = tmp_path / "gains.json"
    gains.write_text(json.dumps({"pid": {"kp": [1.5, 2.5], "ki": [1.0, 1.0], "kd": [0.0, 0.0]}}))
    done = subprocess.run([sys.executable, "-m", "hyq_mj.run", "--out", str(tmp_path / "a"), "--cycles", "1",
                           "--controller", "pid", "--gains", str(gains), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    doc = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert doc["setup"]["gains"] == "custom" and "gain_scheduled" not in doc
    gains.write_text('{"pid": {"kp": [1.0, -2.0], "ki": [0, 0], "kd": [0, 0]}}')
    bad = subprocess.run([sys.executable, "-m", "hyq_mj.run", "--gains", str(gains), "--quiet"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "PIDGains.kp" in bad.stderr and str(gains) in bad.stderr


@pytest.mark.slow
def test_bad_options_are_clear_errors(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for argv, message in (
        (["--cycles", "two"], "whole number"),
        (["--controller", "lqr"], "invalid choice"),
        (["--out", str(afile / "sub")], "cannot create the folder"),
        (["--gains", str(tmp_path)], "cannot be read"),
        (["--video", str(tmp_path / "v.avi")], "must end in .mp4 or .gif"),
    ):
        done = subprocess.run([sys.executable, "-m", "hyq_mj.run", *argv], capture_output=True, text=True)
        assert done.returncode == 2 and message in done.stderr
