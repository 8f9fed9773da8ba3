"""``python -m hyq_mj.tune``: the gain table, the files it writes, and its errors."""

from __future__ import annotations

import json

import pytest

from hyq_mj import run as run_command
from hyq_mj import tune

FILES = ("tune.json", "fig7_valve_bode.png", "plant_bode.png", "tuned_steps.png", "command_steps.png",
         "fig8_linear_vs_nonlinear.png")


@pytest.mark.slow  # end to end, and long: the first CI pass runs it, the floors pass does not
def test_tune_writes_the_table_figures_and_numbers(tmp_path, capsys):
    out = tmp_path / "tune"
    assert tune.main(["--out", str(out), "--maxiter", "15"]) == 0
    captured = capsys.readouterr()
    printed = captured.out
    assert "cut-off" in printed and "PID 3" in printed and "step_info" in printed
    assert "tuning PID 3 knee" in captured.err and "100%" in captured.err  # the progress bar, on stderr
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
    # tune.json is a gains file for python -m hyq_mj.run: its walks come out as tune's own
    assert run_command.main(["--gains", str(out / "tune.json"), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    for name, joints in doc["walking"]["as tuned"].items():
        for joint, values in joints.items():
            assert metrics[name][joint]["IAE"] == pytest.approx(values["IAE"], rel=1e-6)


@pytest.mark.parametrize("options, named", [
    (["--seed", "-1"], "argument --seed: must be a whole number in [0, 4294967295], got -1"),
    (["--seed", str(2**32)], "argument --seed: must be a whole number in [0, 4294967295], got 4294967296"),
    (["--seed", "one"], "argument --seed: must be a whole number in [0, 4294967295], got 'one'"),
    (["--maxiter", "0"], "argument --maxiter: must be a whole number at least 1, got 0"),
    (["--maxiter", "many"], "argument --maxiter: must be a whole number at least 1, got 'many'"),
])
def test_tune_refuses_bad_options_before_any_work(tmp_path, capsys, options, named):
    with pytest.raises(SystemExit) as stop:
        tune.main(["--out", str(tmp_path / "x")] + options)
    assert stop.value.code == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_ctrl_c_during_tune_says_what_was_kept(tmp_path, capsys, monkeypatch):
    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(tune.agreement, "step_opening", interrupt)  # after the valve bench's figure
    out = tmp_path / "x"
    assert tune.main(["--out", str(out), "--quiet"]) == 130
    assert f"interrupted during command steps: kept {out}/ with fig7_valve_bode.png" in capsys.readouterr().err
    monkeypatch.setattr(tune.valve_bench, "frequency_response", interrupt)  # before anything was written
    assert tune.main(["--out", str(tmp_path / "y"), "--quiet"]) == 130
    assert "nothing was written (removed the empty" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()
