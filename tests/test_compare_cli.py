"""``python -m hyq_mj.compare``: the files it writes, and one-line errors for bad input (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hyq_mj.compare.__main__ import run
from hyq_mj.compare.synthetic import simulated, write_csv


@pytest.fixture(scope="module")
def leak_csv(tmp_path_factory):
    from hyq_mj.engine import effects as fx

    recording = simulated(excitation="pulses", duration=1.5, seed=5,
                          effects=(fx.ExternalLeakage(conductance=[[0.0, 2e-13], [0.0, 0.0]]),))
    return write_csv(recording, tmp_path_factory.mktemp("cli") / "leak.csv")


@pytest.mark.slow
def test_the_command_writes_the_comparison_and_a_self_contained_report(leak_csv, tmp_path, capsys):
    out = tmp_path / "out"
    assert run([str(leak_csv), "--out", str(out), "--window", "0.25"]) == 0
    doc = json.loads((out / "comparison.json").read_text())
    assert set(doc) >= {"noise_floor", "nrmse", "flagged_windows", "equations", "conditions", "findings",
                        "sensor_consistency"}
    assert doc["noise_floor"]["channels"]["p_hip_B"]["unit"] == "Pa"
    assert set(doc["nrmse"]) == {"q_hip", "q_knee", "p_hip_A", "p_hip_B", "p_knee_A", "p_knee_B", "p_supply"}
    assert doc["flagged_windows"] and all(set(w) >= {"start", "end", "channels", "conditions", "equations"}
                                          for w in doc["flagged_windows"])
    assert doc["findings"][0]["name"] == "continuity_hip_B"
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 5
    assert "http://" not in html and "https://" not in html  # nothing to fetch
    printed = capsys.readouterr().out
    assert "continuity_hip_B" in printed and "report.html" in printed


def test_nothing_is_written_over_a_folder_that_is_not_empty(leak_csv, tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert run([str(leak_csv), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "not empty" in err and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


@pytest.mark.parametrize("args, message", [
    (["missing.csv"], "no such file"),
    (["{bad}", "--window", "-1"], "--window must be a number of seconds"),
    (["{bad}", "--columns", "{bad}"], "not valid JSON"),
    (["{bad}"], "line 3"),
    (["{short}"], "shorter than one window"),
])
def test_bad_input_is_a_one_line_error(args, message, tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,q_hip_rad,q_knee_rad,u_hip,u_knee\n0.001,0,1,0,0\n0.002,0,x,0,0\n")
    short = write_csv(simulated(excitation="pulses", duration=0.2, seed=1), tmp_path / "short.csv")
    argv = [a.replace("{bad}", str(bad)).replace("{short}", str(short)) for a in args]
    assert run(argv + ["--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_the_module_runs_as_a_command_and_fails_without_a_traceback(tmp_path):
    result = subprocess.run([sys.executable, "-m", "hyq_mj.compare", str(tmp_path / "nope.npz")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "no such file" in result.stderr and "Traceback" not in result.stderr
    np.testing.assert_equal(list(tmp_path.iterdir()), [])
