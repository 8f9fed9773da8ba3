"""The MJCF leg in the manner of MuJoCo Menagerie: names, units, masses, and agreement with the parameters."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hyq_mj import HydraulicParams
from hyq_mj.leg import scenes as model
from hyq_mj.leg.scenes import LegIndex


@pytest.mark.parametrize("scene", model.SCENES)
def test_scene_compiles_at_1khz_with_named_elements(scene):
    m = mujoco.MjModel.from_xml_path(str(model.scene_path(scene)))
    assert m.opt.timestep == 0.001
    for kind, count in (
        (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        (mujoco.mjtObj.mjOBJ_TENDON, m.ntendon),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
    ):
        for i in range(count):
            assert mujoco.mj_id2name(m, kind, i), f"unnamed {kind.name} {i} in scene {scene}"
    idx = LegIndex.of(m)
    assert idx.stroke == pytest.approx([0.07, 0.07])


def test_leg_mass_and_segments():
    m, idx = model.load("fixed")
    femur = m.body("leg/femur").id
    tibia = m.body("leg/tibia").id
    foot = m.body("leg/foot").id
    leg = m.body_mass[m.body("leg/hip_assembly").id] + m.body_mass[[femur, tibia, foot]].sum()
    assert leg == pytest.approx(4.4)  # IROS10 Table I
    assert m.body_mass[femur] == pytest.approx(1.5)
    assert m.body_mass[tibia] + m.body_mass[foot] == pytest.approx(0.8)
    assert np.linalg.norm(m.body_pos[tibia]) == pytest.approx(0.3)
    assert np.linalg.norm(m.body_pos[foot]) == pytest.approx(0.3)
    np.testing.assert_allclose(np.degrees(idx.joint_range), [[-70, 50], [20, 140]])


def test_slider_carries_the_trunk():
    m, idx = model.load("slider")
    assert idx.slider_qpos >= 0
    assert mujoco.mj_getTotalmass(m) == pytest.approx(7.5)  # IROS10 §IV-A lightest tested total


def test_xml_defaults_equal_parameter_defaults():
    """The standalone XML behaves like the default parameters (the simulator writes them anyway)."""
    m, idx = model.load("fixed")
    p = HydraulicParams()
    assert m.tendon_damping[idx.tendon] == pytest.approx(p.friction.viscous)
    assert m.tendon_armature[idx.tendon] == pytest.approx(p.cylinder.moving_mass)
    assert m.tendon_frictionloss[idx.tendon] == pytest.approx(p.friction.static)


def test_unknown_scene_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown scene 'table'"):
        model.scene_path("table")


def test_positive_cylinder_force_extends_both_joints():
    m, idx = model.load("fixed")
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.ctrl[:] = [100.0, 100.0]
    m.opt.gravity[:] = 0
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[idx.dof[0]] > 0  # hip swings back (extension)
    assert d.qfrc_actuator[idx.dof[1]] < 0  # knee straightens (extension)
    assert math.isfinite(d.qacc.sum())


def test_link_lengths_and_joint_ranges_come_from_the_mjcf():
    from hyq_mj.experiments import gait
    from hyq_mj.leg import geometry, scenes

    leg = scenes.leg()
    assert (leg.femur, leg.tibia) == (0.3, 0.3)  # paper §2.1
    assert (gait.FEMUR, gait.TIBIA) == (leg.femur, leg.tibia)
    np.testing.assert_array_equal(gait.JOINT_RANGE, leg.joint_range)
    np.testing.assert_allclose(leg.joint_range, geometry.JOINT_RANGE, atol=1e-12)  # IROS10 Table I


def test_one_home_posture_the_keyframe():
    from hyq_mj.experiments.accuracy import HOME

    np.testing.assert_array_equal(model.home("fixed"), np.radians([-30.0, 60.0]))
    np.testing.assert_array_equal(model.home("slider"), model.home("fixed"))
    np.testing.assert_array_equal(HOME, model.home())
    from hyq_mj import Simulator

    np.testing.assert_array_equal(Simulator().q, HOME)  # a reset without q starts there


def test_a_model_without_the_home_keyframe_is_a_clear_error():
    spec = mujoco.MjSpec.from_file(str(model.scene_path("fixed")))
    for key in list(spec.keys):
        spec.delete(key)
    with pytest.raises(ValueError, match="the model has no keyframe"):
        model.LegIndex.of(spec.compile())
