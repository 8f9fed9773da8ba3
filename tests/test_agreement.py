"""The linear model against the simulator: small and large command steps at Table 2's points, and the closed loop."""

from __future__ import annotations

import control
import numpy as np
import pytest

from hyq_mj.design import agreement
from hyq_mj.design import points as design
from hyq_mj.control.paper import CLASSIC, scaled_table
from hyq_mj.experiments.tracking import SINE_CENTRE
from hyq_mj.design.linear import operating_point, state_space
from hyq_mj.engine.simulator import CONTROL_TIMESTEP
from hyq_mj.tune import LARGE_FACTOR, SMALL_TRAVEL


@pytest.mark.parametrize("point", [0, 1, 2], ids=["PID1", "PID2", "PID3"])
@pytest.mark.parametrize("joint", [0, 1], ids=["hip", "knee"])
def test_small_steps_agree_and_large_steps_part(point, joint):
    q = design.POINTS[point]
    c = agreement.step_opening(q, joint, SMALL_TRAVEL)
    small = agreement.command_step(q, joint, c)
    assert small.time[-1] == pytest.approx(1.0)
    assert np.ptp(small.nonlinear) > np.radians(8)  # it moved (not stuck on the seals' stiction)
    assert small.nrmse < 0.10
    large = agreement.command_step(q, joint, LARGE_FACTOR * c)
    assert large.nrmse > 2 * small.nrmse and large.nrmse > 0.15


def test_command_step_rejects_bad_input():
    with pytest.raises(ValueError, match="joint must be"):
        agreement.command_step(design.POINTS[0], 3, 0.01)
    with pytest.raises(ValueError, match="opening must be"):
        agreement.command_step(design.POINTS[0], 0, 0.0)
    with pytest.raises(ValueError, match="duration"):
        agreement.command_step(design.POINTS[0], 0, 0.01, duration=0.001)
    with pytest.raises(ValueError, match="duration"):
        agreement.command_step(design.POINTS[0], 0, 0.01, duration=float("inf"))
    with pytest.raises(ValueError, match="opening must be"):
        agreement.command_step(design.POINTS[0], 0, True)
    assert agreement.command_step(design.POINTS[0], 0, np.float32(0.01), duration=0.05).opening == pytest.approx(0.01)
    with pytest.raises(ValueError, match="joint must be"):
        agreement.step_opening(design.POINTS[0], 2, 0.1)
    with pytest.raises(ValueError, match="travel must be"):
        agreement.step_opening(design.POINTS[0], 0, -0.1)
    with pytest.raises(ValueError, match="fully open"):
        agreement.step_opening(design.POINTS[0], 0, 3.0, duration=0.02)


def test_linear_tracking_equals_the_closed_loop_transfer():
    """The step-by-step loop (DigitalPID on the discretised model) against python-control's closed loop."""
    gains = scaled_table()[CLASSIC]
    op = operating_point(SINE_CENTRE)
    n = 1500
    t = np.arange(n + 1) * CONTROL_TIMESTEP
    refs = SINE_CENTRE + np.radians(5.0) * np.sin(2 * np.pi * t)[:, None] * np.array([1.0, -1.0])
    q, stable = agreement.linear_tracking(op, gains, refs)
    sysd = control.c2d(state_space(op), CONTROL_TIMESTEP, "zoh")
    loop = control.feedback(sysd * agreement._pid_mimo(gains, np.sign(op.lever_arm)), np.eye(2))
    reference = control.forced_response(loop, T=t, U=(refs - op.q).T).outputs.T[1:] + op.q
    np.testing.assert_allclose(q, reference, atol=1e-9)  # q[k] is the angle after step k, the transfer's y_(k+1)
    assert isinstance(stable, bool)
