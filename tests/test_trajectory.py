"""The walking reference: composite cycloid, inverse kinematics, the paper's convention."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj.conventions import model_from_paper, paper_from_model
from hyq_mj.trajectory import CycloidGait, forward_kinematics, inverse_kinematics


def test_inverse_and_forward_kinematics_round_trip_on_the_foot_path():
    gait = CycloidGait()
    t = np.linspace(0, gait.period, 1001)
    x, z = gait.foot(t)
    q = inverse_kinematics(x, z)
    fx, fz = forward_kinematics(q)
    np.testing.assert_allclose(fx, x, atol=1e-12)
    np.testing.assert_allclose(fz, z, atol=1e-12)
    assert np.all(q[:, 1] > 0)  # the knee flexes (points forward), as on the leg


def test_defaults_reproduce_the_ranges_of_fig_5():
    gait = CycloidGait()
    theta = np.degrees(paper_from_model(gait.joint_angles(np.linspace(0, 2.0, 4001))))
    assert gait.period == 2.0
    assert theta[:, 0].min() == pytest.approx(31, abs=1.5) and theta[:, 0].max() == pytest.approx(99, abs=1.5)
    assert theta[:, 1].min() == pytest.approx(39, abs=1.5) and theta[:, 1].max() == pytest.approx(88, abs=1.5)


def test_the_foot_is_at_rest_on_the_ground_at_lift_off_and_touch_down():
    """Over the ground (hip frame plus the body's travel) the swing starts and ends at rest, so in the hip frame the
    velocity is continuous at both ends: no corner in the references."""
    gait = CycloidGait()
    dt = 1e-6
    t_swing = (1 - gait.duty_factor) * gait.period
    speed = gait.stride / (gait.duty_factor * gait.period)  # body speed, m/s
    for t in (0.0, t_swing):
        before = np.array(gait.foot(t - 2 * dt)) - np.array(gait.foot(t - dt))
        after = np.array(gait.foot(t + dt)) - np.array(gait.foot(t + 2 * dt))
        np.testing.assert_allclose(before / dt, after / dt, atol=1e-4)  # hip-frame velocity continuous
    # mid-swing: moving forward over the ground; early swing: over the ground at rest, so backwards in the hip frame
    x0, _ = gait.foot(1e-4)
    x1, _ = gait.foot(2e-4)
    assert (x1 - x0) / 1e-4 == pytest.approx(-speed, rel=1e-2)
    q = gait.joint_angles(np.linspace(0, gait.period, 4001))
    assert np.abs(np.diff(q, n=2, axis=0)).max() < 1e-4  # smooth: no jump in the joint rates
    # stance: straight line at body speed, on the ground
    t = np.linspace(t_swing + 0.01, gait.period - 0.01, 50)
    x, z = gait.foot(t)
    np.testing.assert_allclose(z, -gait.height)
    np.testing.assert_allclose(np.diff(x) / np.diff(t), -speed)
    _, z_top = gait.foot(t_swing / 2)
    assert z_top == pytest.approx(-gait.height + gait.lift)


def test_conversion_between_conventions():
    q = np.radians([[0.0, 20.0], [-59.0, 88.0]])
    theta = paper_from_model(q)
    np.testing.assert_allclose(np.degrees(theta), [[90.0, 20.0], [31.0, 88.0]])  # femur straight down is 90°
    np.testing.assert_allclose(model_from_paper(theta), q)


def test_bad_gaits_are_clear_errors():
    with pytest.raises(ValueError, match="CycloidGait.stride"):
        CycloidGait(stride=-0.1)
    with pytest.raises(ValueError, match="out of reach"):
        CycloidGait(stride=1.0)
    with pytest.raises(ValueError, match="leaves the joint ranges"):
        CycloidGait(offset=0.25, stride=0.2, height=0.45)
    with pytest.raises(ValueError, match="out of reach"):
        inverse_kinematics(np.array([0.7]), np.array([0.0]))
