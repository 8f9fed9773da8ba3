"""Gain files: tune.json and the example file are accepted by ``run --gains``; the document round-trips."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

from hyq_mj.experiments import outputs
from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.control.pid import PIDGains

EXAMPLE = pathlib.Path(__file__).resolve().parent.parent / "examples" / "gains.json"


def _same(a: PIDGains, b: PIDGains) -> None:
    for k in ("kp", "ki", "kd"):
        np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=1e-12)


def test_a_tune_json_document_round_trips(tmp_path):
    table = (PIDGains(kp=(0.097, 0.102), ki=(0.031, 0.031), kd=(1e-7, 2e-7)),
             PIDGains(kp=(0.106, 0.083), ki=(0.040, 0.026), kd=(3e-7, 4e-7)),
             PIDGains(kp=(0.109, 0.059), ki=(0.034, 0.019), kd=(5e-7, 6e-7)))
    doc = {"valve_bench": {"cutoff_hz": 37.4}, "tuning": [], "gains": outputs.gains_document(table[CLASSIC], table)}
    path = tmp_path / "tune.json"
    path.write_text(json.dumps(doc))
    read = outputs.read_gains(str(path))
    _same(read["pid"], table[CLASSIC])
    for got, want in zip(read["gain_scheduled"], table):
        _same(got, want)


def test_the_example_file_holds_the_papers_gains_as_applied():
    read = outputs.read_gains(str(EXAMPLE))
    paper = scaled_table()
    _same(read["pid"], paper[CLASSIC])
    for got, want in zip(read["gain_scheduled"], paper):
        _same(got, want)


def test_a_bad_gains_object_is_named(tmp_path):
    path = tmp_path / "tune.json"
    path.write_text(json.dumps({"gains": {"pid": {"kp": [1, 1], "ki": [1, 1]}}}))
    with pytest.raises(outputs.OutputError, match=r"--gains .*tune.json: gains: pid: needs exactly the keys"):
        outputs.read_gains(str(path))
    path.write_text(json.dumps({"gains": [1, 2]}))
    with pytest.raises(outputs.OutputError, match=r"tune.json: gains: expected an object"):
        outputs.read_gains(str(path))


def test_the_readme_shows_the_example_file_as_it_is():
    readme = (EXAMPLE.parent.parent / "README.md").read_text(encoding="utf-8")
    assert f"```json\n{EXAMPLE.read_text(encoding='utf-8')}```" in readme
