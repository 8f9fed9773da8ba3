"""The model's cylinders against the datasheet's law-of-cosines formulas (IROS10 eq. 1-5, THESIS Table 6.1)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hyq_mj.leg import geometry
from hyq_mj.leg import scenes as model

SAMPLES = 61


def _sweep(joint: int):
    m, idx = model.load("fixed")
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    qs = np.linspace(*geometry.JOINT_RANGE[joint], SAMPLES)
    lengths, arms = [], []
    for q in qs:
        d.qpos[idx.qpos[joint]] = q
        mujoco.mj_forward(m, d)
        lengths.append(d.ten_length[idx.tendon[joint]])
        dense = np.zeros((m.ntendon, m.nv))
        mujoco.mju_sparse2dense(dense, d.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind)
        arms.append(dense[idx.tendon[joint], idx.dof[joint]])
    return qs, np.array(lengths), np.array(arms), idx


@pytest.mark.parametrize("joint, mounting", [(0, geometry.HIP), (1, geometry.KNEE)])
def test_length_and_lever_arm_follow_the_datasheet(joint, mounting):
    qs, lengths, arms, _ = _sweep(joint)
    np.testing.assert_allclose(lengths, mounting.length(qs), atol=2e-6)  # sites are written to the micrometre
    np.testing.assert_allclose(arms, mounting.lever_arm(qs), atol=2e-5)


def test_datasheet_checks_of_the_formulas():
    """The figures the datasheet derives from its own rows."""
    q_hip = np.linspace(*geometry.JOINT_RANGE[0], 1201)
    q_knee = np.linspace(*geometry.JOINT_RANGE[1], 1201)
    c1, c2 = geometry.HIP.length(q_hip), geometry.KNEE.length(q_knee)
    assert (c1.min(), c1.max()) == pytest.approx((0.2817, 0.3416), abs=1e-4)
    assert (c2.min(), c2.max()) == pytest.approx((0.2809, 0.3426), abs=1e-4)
    assert abs(geometry.HIP.lever_arm(np.radians(50.0))) == pytest.approx(0.0058, abs=1e-4)
    assert abs(geometry.KNEE.lever_arm(np.radians(20.0))) == pytest.approx(0.0057, abs=1e-4)
    assert np.abs(geometry.KNEE.lever_arm(q_knee)).max() == pytest.approx(0.039, abs=2e-4)


@pytest.mark.parametrize("joint", [0, 1])
def test_usable_stroke_covers_the_joint_range(joint):
    """The joint range needs the usable stroke (60 mm; the knee's range 61.7 mm) and leaves margins before the
    end stops at 0 and 70 mm (5 mm nominal; 4.1 mm at the knee, whose range is 1.7 mm longer than 60 mm)."""
    _, lengths, _, idx = _sweep(joint)
    x = lengths - idx.closed_length[joint]
    assert x.max() - x.min() == pytest.approx(0.060, abs=0.002)
    assert x.min() >= 0.004
    assert x.max() <= idx.stroke[joint] - 0.004
