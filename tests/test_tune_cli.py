"""``python -m hyq_mj.tune``: the gain table, the files it writes, and its errors."""

from __future__ import annotations

import json

import pytest

from hyq_mj import tune

FILES = ("tune.json", "fig7_valve_bode.png", "plant_bode.png", "tuned_steps.png", "command_steps.png",
         "fig8_linear_vs_nonlinear.png")


def test_tune_writes_the_table_figures_and_numbers(tmp_path, capsys):
    out = tmp_path / "tune"
    assert tune.main(["--out", str(out), "--maxiter", "15"]) == 0
    printed = capsys.readouterr().out
    assert "cut-off" in printed and "PID 3" in printed and "step_info" in printed
    for name in FILES:
        assert (out / name).stat().st_size > 1000, name
    doc = json.loads((out / "tune.json").read_text())
    assert 35 - 5 <= doc["valve_bench"]["cutoff_hz"]["±10 V"] <= 35 + 5
    assert len(doc["tuning"]) == 6 and all(t["meets_spec"] for t in doc["tuning"])
    for t in doc["tuning"]:
        for info in t["step_info"]:
            assert info["rise_time"] <= 0.3 and info["settling_time"] <= 0.5 and info["overshoot"] <= 10
    assert all(s["nrmse_small"] < 0.10 for s in doc["command_steps"])
    for label in doc["walking"].values():  # the tuned gains track the walk on the simulator
        for run in label.values():
            assert run["hip"]["IAE"] < 60 and run["knee"]["IAE"] < 60  # deg·s over 2 s: mean error below 30°
    # an existing run is never overwritten
    assert tune.main(["--out", str(out)]) == 2
    assert "error" in capsys.readouterr().err


def test_tune_rejects_a_bad_budget(tmp_path, capsys):
    assert tune.main(["--out", str(tmp_path / "x"), "--maxiter", "0"]) == 2
    assert "--maxiter" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        tune.main(["--maxiter", "many"])
