"""The walking reference: composite cycloid, inverse kinematics, the paper's convention."""

from __future__ import annotations

import numpy as np
import pytest

from hyq_mj.control.paper import OPERATING_POINTS
from hyq_mj.control.scheduling import Workspaces
from hyq_mj.leg.conventions import model_from_paper, paper_from_model
from hyq_mj.experiments.gait import (
    FIG5_RANGES_DEG,
    CycloidGait,
    fit_gait,
    forward_kinematics,
    gait_agreement,
    inverse_kinematics,
)


def test_inverse_and_forward_kinematics_round_trip_on_the_foot_path():
    gait = CycloidGait()
    t = np.linspace(0, gait.period, 1001)
    x, z = gait.foot(t)
    q = inverse_kinematics(x, z)
    fx, fz = forward_kinematics(q)
    np.testing.assert_allclose(fx, x, atol=1e-12)
    np.testing.assert_allclose(fz, z, atol=1e-12)
    assert np.all(q[:, 1] > 0)  # the knee flexes (points forward), as on the leg


def test_defaults_pass_near_table_2s_points_in_their_workspaces_and_span_fig_5s_ranges():
    """The stored defaults against the targets they were fitted to (paper convention, deg). Tolerances: PID 2 and
    PID 3 within 1°; PID 1 within 8.5° (the composite cycloid's best: the pair puts the foot 0.14 m above the stance
    line behind the hip, where the cycloid does not lift it; the old gait missed by 9.3°); range ends within 4°."""
    gait = CycloidGait()
    assert gait.period == 2.0 and gait.duty_factor == 0.5
    fit = gait_agreement(gait)
    errors = np.abs(fit.point_errors)
    assert errors[1:].max() < 1.0
    assert errors[0].max() < 8.5
    assert fit.worst_span_error < 4.0
    np.testing.assert_allclose(fit.spans, FIG5_RANGES_DEG, atol=4.0)
    # each pair is met inside its own workspace, as the scheduler classifies it
    workspaces = Workspaces.paper()
    for i, t in enumerate(fit.point_times):
        assert tuple(workspaces.classify(gait.joint_angles(t))) == (i, i)
        theta = np.degrees(paper_from_model(gait.joint_angles(t)))
        np.testing.assert_allclose(theta - np.degrees(OPERATING_POINTS[i]), fit.point_errors[i], atol=1e-9)


def test_defaults_are_the_fit_rounded():
    """``CycloidGait()``'s defaults are ``fit_gait()``'s result for the paper's targets, to 0.1 mm."""
    fitted, agreement = fit_gait()
    default = CycloidGait()
    for name in ("stride", "lift", "height", "offset"):
        assert getattr(default, name) == pytest.approx(getattr(fitted, name), abs=0.6e-4), name
    np.testing.assert_allclose(gait_agreement(default).point_errors, agreement.point_errors, atol=0.05)


def test_fit_gait_recovers_a_gait_from_its_own_cycle():
    """Targets read off a known gait's cycle (its ranges, three configurations on it): the fit returns that gait."""
    known = CycloidGait(stride=0.40, lift=0.10, height=0.48, offset=0.03)
    points = tuple(paper_from_model(known.joint_angles(t)) for t in (0.2, 1.7, 0.9))  # hip decreasing: PID 1..3
    ranges = gait_agreement(known, points).spans
    fitted, agreement = fit_gait(points, ranges)
    for name in ("stride", "lift", "height", "offset"):
        assert getattr(fitted, name) == pytest.approx(getattr(known, name), abs=1e-5), name
    assert agreement.worst_point_error < 1e-3 and agreement.worst_span_error < 1e-3


def test_gait_agreement_uses_the_schedulers_borders():
    hip_borders = np.degrees(paper_from_model(np.array([[b, 0.0] for b in Workspaces.paper().borders[0]]))[:, 0])
    fit = gait_agreement(CycloidGait())
    np.testing.assert_allclose(fit.workspace_spans[0, 0, 0], hip_borders[0], atol=0.1)  # PID 1 starts at 75.5°
    np.testing.assert_allclose(fit.workspace_spans[2, 0, 1], hip_borders[1], atol=0.1)  # PID 3 ends at 53.5°


def test_bad_fit_targets_are_clear_errors():
    with pytest.raises(ValueError, match="hip angles decreasing"):
        fit_gait(OPERATING_POINTS[::-1])
    with pytest.raises(ValueError, match="ranges_deg"):
        fit_gait(ranges_deg=((99.0, 31.0), (39.0, 88.0)))
    with pytest.raises(ValueError, match="pairs"):
        gait_agreement(CycloidGait(), points=(np.radians([87.0, 81.0, 1.0]),))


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
