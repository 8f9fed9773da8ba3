"""The OpenGL backend: EGL (headless, Mesa on CPU machines) unless the user chose one or a display is present."""

from __future__ import annotations

import os


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` to ``egl`` when it is unset and there is no display; return the backend in force.

    Must run before dm_control or MuJoCo's renderer is imported, which read the variable once.
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
    return os.environ.get("MUJOCO_GL", "glfw")
