"""Recordings made by the simulator with an effect hidden in one place are located there: the joint, the chamber
or the equation, and the time windows."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj.compare.locate import locate
from hyq_mj.compare.replay import replay
from hyq_mj.compare.synthetic import Load, simulated
from hyq_mj.engine import effects as fx


def _located(excitation: str = "pulses", **hidden):
    return locate(replay(simulated(excitation=excitation, duration=3.0, seed=7, **hidden)))


def _equation_windows(location, name: str) -> int:
    return sum(name in w.equations for w in location.flagged)


def _continuity(location) -> dict[str, int]:
    return {n: _equation_windows(location, n) for n in location.equation_names if n.startswith("continuity")}


@pytest.fixture(scope="module")
def leak():
    return _located(effects=(fx.ExternalLeakage(conductance=[[0.0, 0.0], [2e-13, 0.0]]),))


def test_a_leak_from_one_chamber_is_located_in_that_chambers_continuity(leak):
    location = leak
    first = location.findings[0]
    assert (first.kind, first.name, first.joint, first.chamber) == ("equation", "continuity_knee_A", "knee", "A")
    windows = len(location.replay.windows)
    counts = _continuity(location)
    assert counts.pop("continuity_knee_A") >= 0.75 * windows, location.findings
    assert max(counts.values()) <= 1, counts  # the other chambers' continuity holds
    assert _equation_windows(location, "torque_hip") + _equation_windows(location, "torque_knee") <= 1
    assert "at the knee chamber A" in first.text


def test_friction_raised_on_one_joint_is_located_in_that_joints_torque_balance():
    # friction shows where the seal slides: under the PID tracking sines, the joints move all the time
    location = _located("pid", effects=(fx.Friction(coulomb=(40.0, 0.0), static=(60.0, 0.0)),))
    first = location.findings[0]
    assert (first.kind, first.name, first.joint) == ("equation", "torque_hip", "hip")
    assert _equation_windows(location, "torque_hip") >= 0.75 * len(location.replay.windows)
    assert _equation_windows(location, "torque_knee") <= 1
    assert max(_continuity(location).values()) <= 1


def test_an_extra_load_for_one_second_is_located_in_the_torque_balance_during_that_second():
    stretch = (1.2, 2.2)
    location = _located(load=Load(*stretch, (0.0, 0.0, -30.0)))
    torque = [w for w in location.flagged if {"torque_hip", "torque_knee"} & set(w.equations)]
    assert torque, location.findings
    assert all(w.end >= stretch[0] and w.start <= stretch[1] for w in torque), [(w.start, w.end) for w in torque]
    inside = [k for k, (a, b) in enumerate(location.replay.windows.bounds(location.replay.observations.recording
                                                                           .time)) if a >= stretch[0] and b <= stretch[1]]
    assert {w.index for w in torque} >= set(inside)
    assert location.findings[0].name in ("torque_hip", "torque_knee")
    assert max(_continuity(location).values()) <= 1


def test_a_sensor_delay_is_named_with_its_lag_and_leaves_the_torque_balance_alone():
    location = _located(effects=(fx.SensorDelay(delay=0.005),))
    delay = [f for f in location.findings if f.kind == "sensor_delay"]
    assert len(delay) == 1 and delay[0].value == pytest.approx(0.005, abs=5e-4)
    assert "5.0 ms" in delay[0].text
    counts = _continuity(location)
    assert min(counts.values()) >= 0.5 * len(location.replay.windows), counts
    assert _equation_windows(location, "torque_hip") + _equation_windows(location, "torque_knee") <= 1
    worst = {c.channel: c.independent for c in location.correlations}
    assert not all(worst.values())  # resid's cross-correlation test sees the residuals follow the commands


def test_the_flagged_windows_name_their_conditions(leak):
    location = leak
    window = location.flagged[0]
    assert window.conditions and all(0.1 <= v <= 1.0 for v in window.conditions.values())
    assert set(location.condition_map) >= {"knee: velocity reversal", "knee: valve inside its overlap",
                                           "knee: hold at rest", "knee: low chamber pressure",
                                           "knee: high flow demand", "knee: high acceleration",
                                           "low supply pressure"}
    entry = location.condition_map["knee: valve inside its overlap"]["continuity_knee_A"]
    assert entry["inside"] > 1.5 and 0 < entry["fraction"] < 1
    assert np.all(np.isfinite(location.position_map["knee"]["edges"]))
