"""The MJCF leg: loading the scenes and the only code that knows the names inside them."""

from __future__ import annotations

import dataclasses
import importlib.resources
import pathlib

import mujoco
import numpy as np

CONTROL_TIMESTEP = 1e-3  # s: one control step, the paper's 1 kHz loop; the scenes' MuJoCo step
SCENES = ("fixed", "slider")
PREFIX = "leg/"  # the prefix under which the scenes attach leg.xml
JOINTS = ("hip", "knee")
CYLINDERS = ("hip_cylinder", "knee_cylinder")


def model_dir() -> pathlib.Path:
    """The folder that holds ``leg.xml`` and the scenes.

    Installed, it is the package data ``hyq_mj.models``; in a source checkout that shadows the installed package,
    it is the ``models/`` folder beside ``hyq_mj/``.
    """
    try:
        return pathlib.Path(str(importlib.resources.files("hyq_mj.models") / "hyq_leg"))
    except ModuleNotFoundError:
        return pathlib.Path(__file__).resolve().parent.parent / "models" / "hyq_leg"


def scene_path(scene: str) -> pathlib.Path:
    """Path of ``scene_<scene>.xml``; ``scene`` is one of ``SCENES``."""
    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r}: choose one of {', '.join(SCENES)}")
    return model_dir() / f"scene_{scene}.xml"


@dataclasses.dataclass(frozen=True)
class LegIndex:
    """Addresses of the leg's elements in a compiled scene. Arrays have shape (2,): (hip, knee).

    Attributes:
      qpos: qpos addresses of the hip and knee joints.
      dof: dof addresses of the hip and knee joints.
      tendon: ids of the hip and knee cylinder tendons.
      actuator: ids of the hip and knee cylinder motors (ctrl = force, N).
      foot_site: id of the foot site.
      foot_geom: id of the foot geom.
      foot_body: id of the foot body.
      slider_qpos: qpos address of the slider joint, or -1 on the fixed scene.
      foot_spring: id of the foot's spring (slide) joint.
      joint_range: (2, 2) joint limits in rad.
      closed_length: (2,) cylinder pin-to-pin length at zero stroke, m (lower end of the tendon range).
      stroke: (2,) cylinder stroke, m (span of the tendon range).
      femur: hip to knee axis, m (the tibia body's offset).
      tibia: knee axis to the foot's centre, m (the foot body's offset).
      home: (2,) hip and knee angles of the ``home`` keyframe, rad: the leg's one home posture.
    """

    qpos: np.ndarray
    dof: np.ndarray
    tendon: np.ndarray
    actuator: np.ndarray
    foot_site: int
    foot_geom: int
    foot_body: int
    slider_qpos: int
    foot_spring: int
    joint_range: np.ndarray
    closed_length: np.ndarray
    stroke: np.ndarray
    femur: float
    tibia: float
    home: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel) -> "LegIndex":
        """Look the leg's elements up by name; a missing name is a ``ValueError`` naming it."""

        def ident(kind: mujoco.mjtObj, name: str) -> int:
            i = mujoco.mj_name2id(model, kind, PREFIX + name)
            if i < 0:
                raise ValueError(f"the model has no {kind.name[6:].lower()} named {PREFIX + name!r}")
            return i

        joints = [ident(mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINTS]
        if model.nkey < 1:
            raise ValueError("the model has no keyframe: the scenes' first keyframe, 'home', is the leg's home posture")
        tendons = np.array([ident(mujoco.mjtObj.mjOBJ_TENDON, n) for n in CYLINDERS])
        slider = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "slider")
        ranges = model.tendon_range[tendons]
        return cls(
            qpos=model.jnt_qposadr[joints].copy(),
            dof=model.jnt_dofadr[joints].copy(),
            tendon=tendons,
            actuator=np.array([ident(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in CYLINDERS]),
            foot_site=ident(mujoco.mjtObj.mjOBJ_SITE, "foot"),
            foot_geom=ident(mujoco.mjtObj.mjOBJ_GEOM, "foot"),
            foot_body=ident(mujoco.mjtObj.mjOBJ_BODY, "foot"),
            slider_qpos=int(model.jnt_qposadr[slider]) if slider >= 0 else -1,
            foot_spring=ident(mujoco.mjtObj.mjOBJ_JOINT, "foot_spring"),
            joint_range=model.jnt_range[joints].copy(),
            closed_length=ranges[:, 0].copy(),
            stroke=(ranges[:, 1] - ranges[:, 0]).copy(),
            femur=float(np.linalg.norm(model.body_pos[ident(mujoco.mjtObj.mjOBJ_BODY, "tibia")])),
            tibia=float(np.linalg.norm(model.body_pos[ident(mujoco.mjtObj.mjOBJ_BODY, "foot")])),
            home=model.key_qpos[0, model.jnt_qposadr[joints]].copy(),
        )


def home(scene: str = "fixed") -> np.ndarray:
    """(2,) the hip and knee angles of the scene's ``home`` keyframe, rad: the leg's one home posture."""
    return load(scene)[1].home.copy()


def leg() -> LegIndex:
    """The leg's index on the fixed scene: link lengths and joint ranges as the MJCF gives them (their one home)."""
    return load("fixed")[1]


def load(scene: str) -> tuple[mujoco.MjModel, LegIndex]:
    """Compile ``scene_<scene>.xml`` and index its leg."""
    model = mujoco.MjModel.from_xml_path(str(scene_path(scene)))
    return model, LegIndex.of(model)
