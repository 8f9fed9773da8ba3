"""``python -m hyq_mj.diagnose`` and ``python -m hyq_mj.blind`` from the command line: bad input is a one-line
error with exit status 2, a run writes diagnosis.json, report.html and a model.json that a Simulator loads."""

from __future__ import annotations

import json
import pathlib

import pytest

from hyq_mj.blind import __main__ as blind_cli
from hyq_mj.blind.synth import Synthesis, synthesise, write_csv
from hyq_mj.diagnose import __main__ as cli
from hyq_mj.diagnose.select import Thresholds
from hyq_mj.engine import effects as fx

KEYS = {"verdict", "effects", "candidates", "noise_floor", "unexplained", "recording", "elapsed_s"}
EFFECT_KEYS = {"name", "joints", "parameters", "evidence", "nrmse_before", "nrmse_after", "score"}


@pytest.fixture(scope="module")
def leak_csv(tmp_path_factory) -> pathlib.Path:
    path = tmp_path_factory.mktemp("rec") / "leak.csv"
    rec = synthesise(Synthesis(duration=1.5, seed=7, controller="p", effects=(
        fx.ExternalLeakage(conductance=((0.0, 0.0), (4e-13, 0.0))),)))
    write_csv(rec, path)
    return path


def _error(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exit_:
        code = cli.main(argv)
        raise SystemExit(code)
    err = capsys.readouterr().err.strip()
    assert exit_.value.code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


def test_bad_input_is_a_one_line_error(capsys, tmp_path, leak_csv) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,q_hip_rad\n0,1\n", encoding="utf-8")
    assert "bad.csv" in _error(capsys, [str(bad), "--out", str(tmp_path / "o1")])
    assert "no such" in _error(capsys, [str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o2")]).lower() \
        or "missing.csv" in _error(capsys, [str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o3")])
    assert "unknown candidate 'leak'" in _error(capsys, [str(leak_csv), "--candidates", "friction,leak"])
    assert "empty" in _error(capsys, [str(leak_csv), "--candidates", ","])
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("x", encoding="utf-8")
    assert "nothing is written over it" in _error(capsys, [str(leak_csv), "--out", str(full)])
    assert "unrecognized" in _error(capsys, [str(leak_csv), "--bogus"])
    assert not (tmp_path / "o1").exists()


@pytest.mark.slow  # end to end, and long: the first CI pass runs it, the floors pass does not
def test_a_run_writes_the_reports_and_a_model_the_simulator_loads(capsys, tmp_path, leak_csv) -> None:
    out = tmp_path / "diag"
    assert cli.main([str(leak_csv), "--out", str(out), "--candidates", "external_leakage", "--quiet"]) == 0
    data = json.loads((out / "diagnosis.json").read_text(encoding="utf-8"))
    assert KEYS <= set(data)
    assert data["verdict"] == "found"
    assert EFFECT_KEYS <= set(data["effects"][0])
    assert data["effects"][0]["name"] == "external_leakage" and data["effects"][0]["joints"] == ["knee"]
    named = [c for c in data["candidates"] if c["label"] == data["effects"][0]["label"]][0]
    own = Thresholds().minimum_for(named["label"])  # each candidate's own minimum
    assert named["finding"] is True and named["gain"] >= named["minimum"] == own
    assert isinstance(data["rivals"], list) and all(r["label"] != named["label"] for r in data["rivals"])
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "Verdict: found" in page and page.count("data:image/png;base64,") == 3
    effects = fx.load(out / "model.json")
    assert effects[0].NAME == "external_leakage" and effects[0].conductance[1][0] > 0
    from hyq_mj import Simulator

    sim = Simulator(effects=effects)
    sim.step([0.1, -0.1])
    assert capsys.readouterr().out.startswith("found")


@pytest.mark.slow  # end to end, and long: the first CI pass runs it, the floors pass does not
def test_blind_cli_runs_end_to_end(capsys, tmp_path) -> None:
    out = tmp_path / "blind"
    assert blind_cli.main(["--cases", "2", "--seed", "1000", "--duration", "1.5", "--fast", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "confusion matrix" in text and "top-1 correct" in text and "time per recording" in text
    stored = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert len(stored) == 2 and {c["controller"] for c in stored} == {"paper"}  # the lab's loop by default
    assert all(isinstance(c["rivals"], list) for c in stored)  # recorded ([] where nothing was found)
    with pytest.raises(SystemExit):
        raise SystemExit(blind_cli.main(["--cases", "0"]))
