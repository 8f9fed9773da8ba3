"""A simulation that has blown up is detected and named, not returned."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from hyq_mj.leg import scenes as leg_model
from hyq_mj.engine import layout as L

if TYPE_CHECKING:
    from hyq_mj.engine.engine import Engine


class BlowUpError(RuntimeError):
    """The simulation diverged or MuJoCo warned; the message names the time, the row, the joint and the quantity."""


def describe(engine: "Engine", row: int) -> str:
    """What is wrong with ``row`` of ``engine`` now, in one sentence."""
    t = float(engine.time[row])
    where = "" if engine.nsim == 1 else f" (row {row})"
    head = f"the simulation blew up at t = {t:.3f} s{where}: "
    warnings = (engine.data.warning.number if engine.batch is None else engine.batch.warning[row, :, 1])
    for w, count in enumerate(np.asarray(warnings)):
        if count:
            name = mujoco.mjtWarning(w).name
            return head + (f"MuJoCo warned {name} ({int(count)}x); the hydraulics are likely too stiff for the step: "
                           "try a finer timestep")
    s, p = engine.state[row], engine.packed[row]
    for j, joint in enumerate(leg_model.JOINTS):
        o, c = j * L.JOINT_STATE, j * L.JOINT_PARAMS
        for name, col in (("chamber A pressure", L.PA), ("chamber B pressure", L.PB)):
            if not s[o + col] < 1e9:
                return head + f"{joint} {name} = {s[o + col]:.3g} Pa"
        x = engine._length[row, j] - p[c + L.CLOSED_LENGTH]
        if not (-0.5 * p[c + L.STROKE] < x < 1.5 * p[c + L.STROKE]):
            q = float(engine.q[row, j])
            return head + (f"{joint} piston at {x:.3g} m of a {p[c + L.STROKE]:.3g} m stroke (joint at "
                           f"{math.degrees(q):.1f}°)")
        if not abs(s[o + L.FORCE]) < 1e9:
            return head + f"{joint} cylinder force = {s[o + L.FORCE]:.3g} N"
    return head + f"supply pressure = {s[L.PS]:.3g} Pa"
