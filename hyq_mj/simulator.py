"""``Simulator``: the MuJoCo leg and its hydraulics, stepped together at 1 kHz."""

from __future__ import annotations

import math
import numbers
from typing import Iterable, Sequence

import mujoco
import numpy as np

from hyq_mj import _validate
from hyq_mj import model as leg_model
from hyq_mj.effects.base import Effect, Readings, overrides
from hyq_mj.hydraulics import layout as L
from hyq_mj.hydraulics.kernel import hydraulic_step
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.hydraulics.supply import relief_flow

CONTROL_TIMESTEP = 1e-3  # s: one call of Simulator.step, the paper's 1 kHz loop


class Simulator:
    """The HyQ leg in MuJoCo with the valve-cylinder-supply model of the paper's §3.

    ``step(u)`` advances 1 ms with the valve commands ``u = (hip, knee)``: ``u`` is the solenoid input voltage
    divided by ``params.valve.full_scale_voltage`` (10 V), so ``u = 1`` is +10 V, the spool's nominal opening
    towards P->A: the cylinder extends, which extends the joint (the hip swings back, the knee straightens).
    Commands beyond ±1 saturate at ±1; a NaN or infinite command is a ``ValueError``.

    Joint convention (model and read-outs): radians; hip 0 with the femur straight down, positive swinging back;
    knee 0 with the leg straight, positive flexing (see ``models/hyq_leg/README.md``). Pressures are absolute, Pa.

    Args:
      scene: ``"fixed"`` (leg on a table, the paper's experiments) or ``"slider"`` (vertical slider, foot contact).
      params: the hydraulic parameters; defaults from the paper and the datasheet.
      timestep: the MuJoCo step in s; 1 ms by default, a whole fraction of 1 ms for a finer reference.
      hydraulic_substeps: hydraulic integration steps per MuJoCo step.
      effects: model extensions (``hyq_mj.effects``), bound in order.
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
        if not isinstance(scene, str):
            raise TypeError(f"scene must be a scene name ({', '.join(leg_model.SCENES)}), got {type(scene).__name__}"
                            " (pass parameters as params=...)")
        params = HydraulicParams() if params is None else params
        if not isinstance(params, HydraulicParams):
            raise TypeError(f"params must be a HydraulicParams, got {type(params).__name__}")
        if not (isinstance(timestep, numbers.Real) and not isinstance(timestep, bool) and timestep > 0):
            raise ValueError(f"timestep must be a number of seconds > 0, got {timestep!r}")
        ratio = CONTROL_TIMESTEP / float(timestep)
        if not (math.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
            raise ValueError(f"timestep must be 1 ms divided by a whole number, got {timestep!r} s")
        hydraulic_substeps = _validate.whole(hydraulic_substeps, "hydraulic_substeps", 1)
        self.scene = scene
        self.params = params
        if mujoco_objects is None:
            self.model, self.index = leg_model.load(scene)
            self.data = mujoco.MjData(self.model)
        else:
            self.model, self.data = mujoco_objects
            self.index = leg_model.LegIndex.of(self.model)
        self.model.opt.timestep = timestep
        self._check_model()
        self._apply_params()
        self._n_physics = int(round(ratio))
        self._n_sub = hydraulic_substeps
        self._h = timestep
        self._state = np.zeros((1, L.STATE_SIZE))
        self._params = params.pack(closed_lengths=self.index.closed_length, substep=timestep / hydraulic_substeps)[None]
        self._command = np.zeros((1, 2))
        self._extra_flow = np.zeros((1, 4))
        self._extra_conductance = np.zeros((1, 4))
        # Views into MuJoCo's memory that the compiled kernel reads and writes directly.
        self._length = self.data.ten_length.reshape(1, -1)
        self._ctrl = self.data.ctrl.reshape(1, -1)
        self._frictionloss = self.model.tendon_frictionloss.reshape(1, -1)
        adr = self.model.ten_J_rowadr
        cols = self.model.ten_J_colind
        self._moment_at = np.array(
            [adr[t] + list(cols[adr[t] : adr[t] + self.model.ten_J_rownnz[t]]).index(dof)
             for t, dof in zip(self.index.tendon, self.index.dof)]
        )
        self.effects = tuple(effects)
        for effect in self.effects:
            if not isinstance(effect, Effect):
                raise TypeError(f"effects must be hyq_mj.effects.Effect instances, got {type(effect).__name__}")
            effect.bind(self)
        self._force_effects = [e for e in self.effects if overrides(e, "force")]
        self._flow_effects = [e for e in self.effects if overrides(e, "flow")]
        self._sense_effects = [e for e in self.effects if overrides(e, "sense")]
        self._step_effects = [e for e in self.effects if overrides(e, "after_step")]
        # the arguments of every kernel call: arrays the kernel reads and writes in place
        self._kernel_args = (
            self._state, self._params, self._command, self._length, self._extra_flow, self._extra_conductance,
            self._h, self._n_sub, self._ctrl, self._frictionloss,
        )
        self._plain = self._n_physics == 1 and not self.effects  # the common case takes the shortest path
        self.resets = -1  # how many times reset() ran after construction (the first runs below)
        self.reset()

    # ----------------------------------------------------------------------------------------------------------
    def _check_model(self) -> None:
        idx, p = self.index, self.params.cylinder
        if list(idx.tendon) != [0, 1] or list(idx.actuator) != [0, 1] or self.model.nu != 2:
            raise ValueError("the scene must define exactly the two cylinder motors, on tendons 0 (hip) and 1 (knee)")
        for j, name in enumerate(leg_model.JOINTS):
            if abs(idx.stroke[j] - p.stroke) > 1e-9:
                raise ValueError(
                    f"CylinderParams.stroke ({p.stroke} m) differs from the {name} cylinder tendon's range span in "
                    f"the MJCF ({idx.stroke[j]:.6f} m)"
                )

    def _apply_params(self) -> None:
        """Write the parameters MuJoCo integrates itself: viscous friction (implicit) and the moving mass."""
        t = self.index.tendon
        self.model.tendon_damping[t] = self.params.friction.viscous
        self.model.tendon_armature[t] = self.params.cylinder.moving_mass
        self.model.tendon_frictionloss[t] = self.params.friction.static

    # ----------------------------------------------------------------------------------------------------------
    def reset(
        self,
        q: Sequence[float] | None = None,
        dq: Sequence[float] | None = None,
        *,
        pressures: np.ndarray | None = None,
    ) -> None:
        """Start again at rest (or at ``dq``) in joint position ``q`` (rad), with the valves centred.

        Without ``pressures`` the chambers start at the pressures that hold the leg against gravity with the least
        departure from mid-supply pressure, and the supply at its steady pressure with the valves closed.

        Args:
          q: (2,) hip and knee angles, rad; default the scene's ``home`` keyframe.
          dq: (2,) joint velocities, rad/s; default zero.
          pressures: (2, 2) chamber pressures [joint, A/B], Pa absolute.
        """
        m, d, idx = self.model, self.data, self.index
        self.resets += 1
        # the dry-friction level of a cylinder at rest: set before any forward pass builds the constraints from it
        self._frictionloss[0] = self.params.friction.static
        mujoco.mj_resetDataKeyframe(m, d, 0)
        if q is not None:
            q = _vector(q, "q", "rad")
            lo, hi = idx.joint_range[:, 0], idx.joint_range[:, 1]
            for j, name in enumerate(leg_model.JOINTS):
                if not lo[j] <= q[j] <= hi[j]:
                    raise ValueError(
                        f"q[{j}] ({name}) = {q[j]:.4f} rad ({math.degrees(q[j]):.1f}°) is outside the joint range "
                        f"[{math.degrees(lo[j]):.0f}°, {math.degrees(hi[j]):.0f}°]"
                    )
            d.qpos[idx.qpos] = q
        if dq is not None:
            d.qvel[idx.dof] = _vector(dq, "dq", "rad/s")
        mujoco.mj_forward(m, d)
        if idx.slider_qpos >= 0:
            # stand: the foot spring carries the whole weight, the foot sits on the floor
            weight = mujoco.mj_getTotalmass(m) * -m.opt.gravity[2]
            d.qpos[m.jnt_qposadr[idx.foot_spring]] = weight / m.jnt_stiffness[idx.foot_spring]  # + compresses
            mujoco.mj_forward(m, d)
            d.qpos[idx.slider_qpos] -= d.geom_xpos[idx.foot_geom, 2] - m.geom_size[idx.foot_geom, 0]
            mujoco.mj_forward(m, d)
        fluid = self.params.fluid
        s = self._state[0]
        s[:] = 0.0
        s[L.PS] = self._steady_supply_pressure()
        if pressures is None:
            pressures = self._holding_pressures(s[L.PS])
        try:
            pressures = np.asarray(pressures, dtype=float)
        except (TypeError, ValueError):
            pressures = np.full(1, np.nan)
        if pressures.shape != (2, 2) or not np.all(np.isfinite(pressures)) or np.any(pressures <= 0):
            raise ValueError(f"pressures must be a (2, 2) array [joint, A/B] of finite absolute pressures > 0 Pa, "
                             f"got {pressures!r}")
        for j in range(2):
            o = j * L.JOINT_STATE
            s[o + L.PA], s[o + L.PB] = pressures[j]
            s[o + L.LENGTH] = d.ten_length[idx.tendon[j]]
            s[o + L.FORCE] = self.params.cylinder.force(*pressures[j], fluid.tank_pressure)
            self._ctrl[0, j] = s[o + L.FORCE]
        self._command[:] = 0.0
        # mj_forward above left the kinematics of this state in data, as mj_step1 would: step() starts at step2.
        for effect in self.effects:
            effect.reset(self)
        self._add_effect_forces()

    def _steady_supply_pressure(self) -> float:
        """Supply pressure with both valves centred: pump flow = relief flow + leakage (Newton iterations)."""
        sup, fl, va = self.params.supply, self.params.fluid, self.params.valve
        g = va.leakage_conductance
        p = sup.cracking_pressure + sup.override * sup.pump_flow
        for _ in range(50):
            q, dq = relief_flow(p, sup.cracking_pressure, sup.override, sup.relief_transition)
            # each valve leaks P->A->T and P->B->T: two series pairs of conductance g, i.e. g per valve
            r = sup.pump_flow - q - 2.0 * g * (p - fl.tank_pressure)
            step = r / (dq + 2.0 * g)
            p += step
            if abs(step) < 1e-6:
                break
        return p

    def _holding_pressures(self, p_s: float) -> np.ndarray:
        """Chamber pressures whose force holds the leg against gravity, nearest to mid-supply pressure."""
        cyl, p_t = self.params.cylinder, self.params.fluid.tank_pressure
        a1, a2 = cyl.piston_area, cyl.ring_area
        mid = 0.5 * (p_s + p_t)
        out = np.empty((2, 2))
        for j, force in enumerate(self._gravity_forces()):
            # (pa - p_t) a1 - (pb - p_t) a2 = force with pa = mid + l a1, pb = mid - l a2
            lam = (force - (mid - p_t) * (a1 - a2)) / (a1 * a1 + a2 * a2)
            out[j] = np.clip([mid + lam * a1, mid - lam * a2], self.params.fluid.vapour_pressure, p_s)
        return out

    def _gravity_forces(self) -> np.ndarray:
        """Cylinder forces (2,), N, that hold the leg still at the current state.

        On the table they balance the joints' bias forces; on the slider the foot also carries the whole weight on
        the floor, whose reaction acts on the joints through the foot's Jacobian.
        """
        m, d, idx = self.model, self.data, self.index
        torque = d.qfrc_bias.copy()
        if idx.slider_qpos >= 0:
            jac = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jac, None, idx.foot_site)
            weight = mujoco.mj_getTotalmass(m) * -m.opt.gravity[2]
            torque -= jac[2] * weight
        return torque[idx.dof] / self.lever_arm

    # ----------------------------------------------------------------------------------------------------------
    def step(self, u: Sequence[float]) -> None:
        """Advance 1 ms with valve commands ``u = (hip, knee)`` in [-1, 1] (beyond saturates)."""
        try:
            u0, u1 = u.tolist() if type(u) is np.ndarray else u
            if type(u0) is not float or type(u1) is not float:  # the common case (floats) skips the checks
                if isinstance(u0, (str, bytes)) or isinstance(u1, (str, bytes)):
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
            hydraulic_step(*self._kernel_args)
            return
        for _ in range(self._n_physics):
            if self._flow_effects:
                self._collect_effect_flows()
            mujoco.mj_step2(self.model, self.data)
            mujoco.mj_step1(self.model, self.data)
            hydraulic_step(*self._kernel_args)
            if self._force_effects:
                self._add_effect_forces()
        for effect in self._step_effects:
            effect.after_step(self)

    def _collect_effect_flows(self) -> None:
        self._extra_flow[:] = 0.0
        self._extra_conductance[:] = 0.0
        for effect in self._flow_effects:
            out = effect.flow(self)
            if not (isinstance(out, tuple) and len(out) == 2):
                raise ValueError(f"{type(effect).__name__}.flow must return (q, dq_dp), got {out!r}")
            self._extra_flow[0] += _effect_array(out[0], (2, 2), effect, "flow q", "m³/s")
            self._extra_conductance[0] += _effect_array(out[1], (2, 2), effect, "flow dq_dp", "m³/(s·Pa)")

    def _add_effect_forces(self) -> None:
        for effect in self._force_effects:
            self._ctrl[0] += _effect_array(effect.force(self), (2,), effect, "force", "N")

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
        """(2,) force each cylinder applies for the next step, N: hydraulic force plus effects' forces."""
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

    def truth(self) -> Readings:
        """The true values of what the sensors measure, now."""
        return Readings(time=self.time, q=self.q, dq=self.dq, pressures=self.pressures,
                        supply_pressure=self.supply_pressure)

    def readings(self) -> Readings:
        """What the sensors report now: ``truth()`` passed through every effect's ``sense``, in order."""
        r = self.truth()
        for effect in self._sense_effects:
            r = effect.sense(self, r)
            if not isinstance(r, Readings):
                raise ValueError(f"{type(effect).__name__}.sense must return Readings, got {type(r).__name__}")
        return r

    def _chamber_field(self, a: int, b: int) -> np.ndarray:
        return self._state[0, [[a, b], [L.JOINT_STATE + a, L.JOINT_STATE + b]]]

    def _joint_field(self, field: int) -> np.ndarray:
        s = self._state[0]
        return np.array([s[field], s[L.JOINT_STATE + field]])


def _effect_array(value: object, shape: tuple[int, ...], effect: Effect, hook: str, unit: str) -> np.ndarray:
    """An effect's output as a flat float array of ``shape``; anything else is a ValueError naming the effect."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f"{type(effect).__name__}.{hook} must be finite numbers of shape {shape} in {unit}, "
                         f"got {value!r}")
    return array.reshape(-1)


def _vector(value: Sequence[float], name: str, unit: str) -> np.ndarray:
    return np.array(_validate.pair(value, name, unit))
