"""Gain scheduling: hysteresis, switch counts, and switches that do not kick the valve command."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj.control.paper import CLASSIC, TABLE_2, normalised, scaled_table
from hyq_mj.control.pid import DigitalPID
from hyq_mj.control.scheduling import GainScheduler, Workspaces
from hyq_mj.leg.conventions import model_from_paper


def test_paper_borders_lie_between_the_operating_points():
    ws = Workspaces.paper()
    np.testing.assert_allclose(np.degrees(ws.borders[0]), [75.5 - 90.0, 53.5 - 90.0])  # paper 75.5°, 53.5°
    np.testing.assert_allclose(np.degrees(ws.borders[1]), [72.5, 55.0])
    assert ws.gains == scaled_table()
    assert scaled_table()[CLASSIC].kp == pytest.approx((4.0 * 0.3 / 10, 3.4 * 0.8 / 10))
    assert normalised(TABLE_2[0]).kd == pytest.approx((0.00034, 0.0002))


def test_hysteresis_on_a_trajectory_that_dithers_across_a_border():
    ws = Workspaces.paper(selector=None)
    border = ws.borders[1][1]  # knee, between PID 2 and PID 3
    scheduler = GainScheduler(ws)
    scheduler.reset(np.array([0.0, border + 0.05]))  # knee in PID 2
    assert scheduler.current[1] == 1
    dither = border + np.radians(1.5) * np.sin(np.linspace(0, 40 * np.pi, 2000))  # ±1.5° < 2° hysteresis
    for k in dither:
        scheduler.update(np.array([0.0, k]))
    assert scheduler.switches.sum() == 0 and scheduler.current[1] == 1
    # a real crossing, dithering on the far side: one switch only
    for k in border - np.radians(3) + np.radians(1.5) * np.sin(np.linspace(0, 40 * np.pi, 2000)):
        scheduler.update(np.array([0.0, k]))
    assert scheduler.current[1] == 2
    assert scheduler.switches[1].tolist() == [0, 1]
    # the same dither without hysteresis would switch on every crossing
    plain = GainScheduler(Workspaces(ws.borders, ws.gains, hysteresis=0.0, selector=None))
    plain.reset(np.array([0.0, border + 0.05]))
    for k in dither:
        plain.update(np.array([0.0, k]))
    assert plain.switches[1, 1] > 20


def test_shared_selector_switches_both_joints_together():
    scheduler = GainScheduler(Workspaces.paper())
    scheduler.reset(model_from_paper(np.radians([90.0, 40.0])))
    assert scheduler.current.tolist() == [0, 0]
    scheduler.update(model_from_paper(np.radians([60.0, 80.0])))  # the knee's own angle plays no part
    assert scheduler.current.tolist() == [1, 1]
    hip = scheduler.gains()
    assert hip.kp == (scaled_table()[1].kp[0], scaled_table()[1].kp[1])


def _outputs(transfer: str) -> np.ndarray:
    """PID outputs over 200 samples of a slowly growing error, switching from PID 3's to PID 1's gains at 100."""
    low, high = scaled_table()[2], scaled_table()[0]
    e = np.radians([15.0, -12.0]) * np.ones((200, 2)) + np.linspace(0, 0.01, 200)[:, None]
    pid = DigitalPID(low)
    out = []
    for k, ek in enumerate(e):
        if k == 100:
            pid.retune(high, transfer=transfer)
        out.append(pid(ek))
    return np.array(out)


@pytest.mark.parametrize("transfer", ["ramp", "bumpless"])
def test_a_switch_does_not_kick_the_command(transfer):
    kick = np.abs(np.diff(_outputs("step"), axis=0))[99]  # an abrupt switch: a step of kp change × error
    natural = np.abs(np.diff(_outputs("step"), axis=0))[:98].max(axis=0)
    assert np.all(kick > 50 * natural)
    jumps = np.abs(np.diff(_outputs(transfer), axis=0))[99:]
    assert np.all(jumps.max(axis=0) < kick / 10)  # spread over the ramp, or absorbed by the integral


def test_a_scheduled_switch_inside_the_controller_does_not_kick():
    """The reference crosses a border while the leg stands still: the command changes smoothly through the switch."""
    from hyq_mj import Simulator
    from hyq_mj.control.position import PositionController

    sim = Simulator()
    ws = Workspaces.paper()
    controller = PositionController(sim, ws, deadband_width=None)
    q = model_from_paper(np.radians([60.0, 60.0]))
    border = ws.borders[0][1]  # hip, PID 2 / PID 3
    refs = np.stack([np.linspace(border + 0.1, border - 0.1, 400), np.full(400, q[1])], axis=1)
    controller.reset(refs[0])
    out = np.array([controller(r, q) for r in refs])
    assert controller.scheduler.switches[0].tolist() == [0, 1]
    jumps = np.abs(np.diff(out, axis=0)).max(axis=0)
    steady = np.abs(np.diff(out[:100], axis=0)).max(axis=0)
    assert np.all(jumps < 3 * steady + 1e-9)


def test_bad_workspaces_and_controller_options():
    from hyq_mj import Simulator
    from hyq_mj.control.position import PositionController

    with pytest.raises(ValueError, match="Workspaces.borders must be two angles"):
        Workspaces(borders=(0.1, 0.2), gains=scaled_table())
    with pytest.raises(ValueError, match="Workspaces.hysteresis"):
        Workspaces(borders=((0.2, 0.1), (0.2, 0.1)), gains=scaled_table(), hysteresis=float("nan"))
    with pytest.raises(ValueError, match="transfer must be"):
        PositionController(Simulator(), Workspaces.paper(), transfer="smooth")
