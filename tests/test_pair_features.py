"""``scripts/pair_features.py``: its figures from hand-made scores, and its stored-score judgement of the best pair
(``select.accept_pair`` and ``select.explains`` on ``calibrate.Stored``) against ``blind.calibrate.rederive`` on the
stored tuning rerun."""

from __future__ import annotations

import importlib.util
import json
import math
import pathlib

import numpy as np
import pytest

from hyq_mj.blind.calibrate import rederive
from hyq_mj.blind.score import load
from hyq_mj.diagnose.candidates import candidates
from hyq_mj.diagnose.select import Thresholds

ROOT = pathlib.Path(__file__).resolve().parents[1]
STORED = ROOT / "benchmarks" / "blind" / "tuning-detail" / "pairs-164-082ad0b.json"


def _script():
    spec = importlib.util.spec_from_file_location("pair_features", ROOT / "scripts" / "pair_features.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_features_of_a_hand_made_pair():
    single = dict(floor=10.0, channels=[[50, 4], [50, 2], [50, 1], [50, 1], [50, 1], [50, 1]],
                  windows=[[20, 10], [20, 10], [20, 10]])
    pair = dict(floor=4.0, channels=[[50, 1], [50, 2], [50, 1], [50, 1], [50, 0.5], [50, 0.5]],
                windows=[[20, 5], [20, 2], [20, 12]], values=[1e-4, 0.6], stds=[1e-6, 0.03])
    nulls = {"supply_droop": np.array([1.0]), "payload_mass[knee]": np.array([0.0])}
    f = _script().features(single, pair, "supply_droop", nulls)
    assert f["further"] == pytest.approx(0.6)
    assert f["joint"] == pytest.approx((10 - 6) / 10)  # a partner of the whole leg: every channel
    assert f["max ch"] == pytest.approx(0.75)  # q_hip: 4 -> 1
    assert f["win med"] == pytest.approx(0.5)
    assert f["win up"] == pytest.approx(2 / 3)
    assert f["rel std"] == pytest.approx(0.03 / 0.4)  # the partner's value 0.6 against its null 1.0
    knee = _script().features(single, pair, "payload_mass[knee]", nulls)
    assert knee["joint"] == pytest.approx((4 - 3) / 4)  # q_knee, p_knee_A, p_knee_B: 2+1+1 -> 2+0.5+0.5
    assert knee["rel std"] == pytest.approx(0.03 / 0.6)
    assert math.isinf(_script().features(single, dict(pair, values=[1e-4, 1.0]), "supply_droop", nulls)["rel std"])


def test_the_scripts_pair_rule_gives_the_calibrations_answers_on_the_stored_rerun():
    module = _script()
    t = Thresholds()
    nulls = {c.label: c.null for c in candidates()}
    rows = json.loads(STORED.read_text(encoding="utf-8"))
    outcomes = load(STORED)
    assert len(rows) == 164 and sum(o.kind == "two" for o in outcomes) == 36
    for row, o in zip(rows, outcomes):
        assert module.decide(o, t, nulls, None, None) == rederive(row, t)[1], o.seed
    # the looser rule can only add second effects beside a first one
    for o in outcomes:
        loose = module.decide(o, t, nulls, 0.0, 1.0)
        assert loose == module.decide(o, t, nulls, None, None) or len(loose) == 2, o.seed
