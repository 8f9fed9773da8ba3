"""``Simulator``: the MuJoCo leg and its hydraulics, stepped together at 1 kHz (the engine's N = 1 view)."""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import mujoco
import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.engine import CONTROL_TIMESTEP, Engine
from hyq_mj.engine.kernel import hydraulic_step
from hyq_mj.engine.rest import moment_indices
from hyq_mj.hydraulics.params import HydraulicParams


class Simulator:
    """The HyQ leg in MuJoCo with the valve-cylinder-supply model of the paper's §3.

    ``step(u)`` advances 1 ms with the valve commands ``u = (hip, knee)``: ``u`` is the solenoid input voltage
    divided by ``params.valve.full_scale_voltage`` (10 V), so ``u = 1`` is +10 V, the spool's nominal opening
    towards P->A: the cylinder extends, which extends the joint (the hip swings back, the knee straightens).
    Commands beyond ±1 saturate at ±1; a NaN, infinite or boolean command is a ``ValueError``. A step after which
    the simulation has blown up (a MuJoCo warning, a diverging pressure or piston) raises ``BlowUpError``.

    Joint convention (model and read-outs): radians; hip 0 with the femur straight down, positive swinging back;
    knee 0 with the leg straight, positive flexing (see ``models/hyq_leg/README.md``). Pressures are absolute, Pa.

    Args:
      scene: ``"fixed"`` (leg on a table, the paper's experiments) or ``"slider"`` (vertical slider, foot contact).
      params: the hydraulic parameters; defaults from the paper and the datasheet.
      timestep: the MuJoCo step in s; 1 ms by default, a whole fraction of 1 ms for a finer reference.
      hydraulic_substeps: hydraulic integration steps per MuJoCo step.
      effects: effect records (``hyq_mj.engine.effects``) that extend the nominal model; sensor models among
        them act on recorded trajectories (``rollout``), not on the read-outs here, which are the true values.
      mujoco_objects: an ``(MjModel, MjData)`` pair compiled from the scene's XML by the caller (a dm_control
        ``Physics``, say) to integrate the hydraulics on, instead of loading the scene; the simulator then writes its
        parameters into that model and drives that data.
    """

    def __init__(
        self,
        scene: str = "fixed",
        params: HydraulicParams | None = None,
        *,
        timestep: float = CONTROL_TIMESTEP,
        hydraulic_substeps: int = 1,
        effects: Iterable[Effect] = (),
        mujoco_objects: tuple[mujoco.MjModel, mujoco.MjData] | None = None,
    ) -> None:
        params = HydraulicParams() if params is None else params
        if not isinstance(params, HydraulicParams):
            raise TypeError(f"params must be a HydraulicParams, got {type(params).__name__}")
        self.resets = -1  # how many times reset() ran after construction (the engine's first runs below)
        self.engine = Engine(scene, 1, params=params, effects=tuple(effects), timestep=timestep,
                             hydraulic_substeps=hydraulic_substeps, mujoco_objects=mujoco_objects)
        e = self.engine
        self.scene, self.params, self.effects = scene, params, e.rows[0].effects
        self.model, self.data, self.index = e.model, e.data, e.index
        self._state, self._command, self._ctrl = e.state, e.command, e._ctrl
        # the arguments of every kernel call: arrays the kernel reads and writes in place
        self._kernel_args = e.kernel_args
        self._plain = e.n_physics == 1  # the common case takes the shortest path
        self._moment_at = moment_indices(self.model, self.index)
        self.resets = 0

    @property
    def hydraulics(self) -> HydraulicParams:
        """The parameters the step integrates: ``params`` as the effects change them."""
        return self.engine.rows[0].params

    def reset(
        self,
        q: Sequence[float] | None = None,
        dq: Sequence[float] | None = None,
        *,
        pressures: np.ndarray | None = None,
        spool: Sequence[float] | None = None,
    ) -> None:
        """Start again at rest (or at ``dq``) in joint position ``q`` (rad), with the valves centred (or ``spool``).

        Every argument is checked before anything changes. Without ``pressures`` the chambers start at the
        pressures that hold the leg against gravity with the least departure from mid-supply pressure, and the
        supply at its steady pressure with the valves closed.

        Args:
          q: (2,) hip and knee angles, rad; default the scene's ``home`` keyframe.
          dq: (2,) joint velocities, rad/s, |dq| <= 100; default zero.
          pressures: (2, 2) chamber pressures [joint, A/B], Pa absolute, in (0, 1e8].
          spool: (2,) spool positions, normalised; default centred.
        """
        self.engine.reset(q, dq, pressures=pressures, spool=spool)
        self.resets += 1

    # ----------------------------------------------------------------------------------------------------------
    def step(self, u: Sequence[float]) -> None:
        """Advance 1 ms with valve commands ``u = (hip, knee)`` in [-1, 1] (beyond saturates)."""
        try:
            u0, u1 = u.tolist() if type(u) is np.ndarray else u
            if type(u0) is not float or type(u1) is not float:  # the common case (floats) skips the checks
                if isinstance(u0, (str, bytes, bool, np.bool_)) or isinstance(u1, (str, bytes, bool, np.bool_)):
                    raise TypeError
                u0 = float(u0)
                u1 = float(u1)
        except (TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"u must be two numbers (hip, knee), got {u!r}") from error
        if not (math.isfinite(u0) and math.isfinite(u1)):
            raise ValueError(f"u must be finite, got {u!r}")
        self._command[0] = (-1.0 if u0 < -1.0 else (1.0 if u0 > 1.0 else u0),
                            -1.0 if u1 < -1.0 else (1.0 if u1 > 1.0 else u1))
        if self._plain:
            mujoco.mj_step2(self.model, self.data)
            mujoco.mj_step1(self.model, self.data)
            if hydraulic_step(*self._kernel_args) >= 0:
                self.engine.raise_blowup(0)
            return
        self.engine.advance()

    # ---------------------------------------------------------------------------------------- read-outs (SI) ---
    @property
    def time(self) -> float:
        """Simulated time, s."""
        return float(self.data.time)

    @property
    def q(self) -> np.ndarray:
        """(2,) hip and knee angles, rad."""
        return self.data.qpos[self.index.qpos].copy()

    @property
    def dq(self) -> np.ndarray:
        """(2,) hip and knee velocities, rad/s."""
        return self.data.qvel[self.index.dof].copy()

    @property
    def pressures(self) -> np.ndarray:
        """(2, 2) chamber pressures [joint, A/B], Pa absolute; A is the piston side."""
        return self._chamber_field(L.PA, L.PB)

    @property
    def supply_pressure(self) -> float:
        """Supply pressure P_S, Pa absolute."""
        return float(self._state[0, L.PS])

    @property
    def spool(self) -> np.ndarray:
        """(2,) spool positions, normalised: ±1 is the nominal opening, |z| < overlap is closed."""
        return self._joint_field(L.Z)

    @property
    def command(self) -> np.ndarray:
        """(2,) valve commands of the last step after saturation, in [-1, 1] (× 10 V)."""
        return self._command[0].copy()

    @property
    def hydraulic_force(self) -> np.ndarray:
        """(2,) hydraulic force of eq. 12 for each cylinder, N, positive extending."""
        return self._joint_field(L.FORCE)

    @property
    def cylinder_force(self) -> np.ndarray:
        """(2,) force each cylinder applies for the next step, N: the hydraulic force less a dynamic friction law's."""
        return self._ctrl[0].copy()

    @property
    def cylinder_length(self) -> np.ndarray:
        """(2,) pin-to-pin cylinder lengths, m (MuJoCo's tendon lengths)."""
        return self.data.ten_length[self.index.tendon].copy()

    @property
    def piston_position(self) -> np.ndarray:
        """(2,) piston positions x, m, 0 = fully retracted, ``stroke`` = fully extended."""
        return self.cylinder_length - self.index.closed_length

    @property
    def piston_velocity(self) -> np.ndarray:
        """(2,) mean piston speeds over the last MuJoCo step, m/s, positive extending."""
        return self._joint_field(L.VELOCITY)

    @property
    def lever_arm(self) -> np.ndarray:
        """(2,) signed lever arms dc/dq of the cylinders about their joints, m/rad (MuJoCo's tendon Jacobian)."""
        return self.data.ten_J[self._moment_at].copy()

    @property
    def polarity(self) -> np.ndarray:
        """(2,) sign of dq/du: +1 where a positive command raises the joint angle (hip), -1 where it lowers it (knee).

        An extending cylinder extends both joints: the hip angle grows, the knee angle shrinks. A joint-space
        controller multiplies its output by this to get valve commands. Constant over the joint ranges.
        """
        return np.sign(self.lever_arm)

    @property
    def joint_torque(self) -> np.ndarray:
        """(2,) torques of the cylinders about their joints at the current state, N·m: lever arm × force."""
        return self.lever_arm * self.cylinder_force

    @property
    def chamber_flows(self) -> np.ndarray:
        """(2, 2) mean net inflows into the chambers over the last step [joint, A/B], m³/s."""
        return self._chamber_field(L.FLOW_A, L.FLOW_B)

    @property
    def inflow_volumes(self) -> np.ndarray:
        """(2, 2) cumulative net inflow volumes into the chambers since reset [joint, A/B], m³."""
        return self._chamber_field(L.VOLUME_A, L.VOLUME_B)

    @property
    def supply_flows(self) -> np.ndarray:
        """(2,) mean flows drawn from the supply by the hip and knee valves over the last step, m³/s."""
        return self._joint_field(L.SUPPLY_FLOW)

    @property
    def relief_flow(self) -> float:
        """Mean relief-valve flow over the last step, m³/s."""
        return float(self._state[0, L.RELIEF_FLOW])

    @property
    def dry_friction(self) -> np.ndarray:
        """(2,) force of a dynamic friction law (LuGre effect) on each piston over the last step, N, opposing the
        motion; 0 under the static law, whose force is MuJoCo's friction constraint."""
        return self._joint_field(L.DRY_FRICTION)

    def _chamber_field(self, a: int, b: int) -> np.ndarray:
        return self._state[0, [[a, b], [L.JOINT_STATE + a, L.JOINT_STATE + b]]]

    def _joint_field(self, field: int) -> np.ndarray:
        s = self._state[0]
        return np.array([s[field], s[L.JOINT_STATE + field]])
