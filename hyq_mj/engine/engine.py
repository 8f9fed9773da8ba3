"""``Engine``: N leg simulations with their hydraulics, stepped together at 1 kHz; the one step of hyq_mj.

MuJoCo runs on one ``MjData`` for N = 1 (``mj_step2``/``mj_step1``, measured faster than a batch of one) and on
``mujoco.batch.Batch``'s thread pool for N > 1; the compiled hydraulic kernel (``engine.kernel``) runs over the N
rows in both cases, each row with its own parameters and effects (``engine.pack.Row``). ``Simulator`` is its N = 1
view, ``BatchSimulator`` its N-row view, ``rollout`` records it.

Timing, the same on both paths: MuJoCo's step moves the joints under the force the kernel computed after the last
step; the kernel then integrates the hydraulics over the same interval. The dry-friction level the kernel computes
enters MuJoCo's friction constraint when the constraint is next built, 2 ms after the speed it came from
(``hydraulics.friction``); the batch keeps one step of levels in hand (``_shift``) so that it matches.
"""

from __future__ import annotations

import copy
import math
import numbers
from typing import Sequence

import mujoco
import mujoco.batch
import numpy as np

from hyq_mj import _validate
from hyq_mj.leg import scenes as leg_model
from hyq_mj.leg.scenes import CONTROL_TIMESTEP
from hyq_mj._jit import jit
from hyq_mj.engine import layout as L
from hyq_mj.engine import coupling
from hyq_mj.engine.blowup import BlowUpError, describe
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.kernel import hydraulic_step
from hyq_mj.engine.pack import Row, build_row, effect_set
from hyq_mj.engine.rest import rest_state
from hyq_mj.hydraulics.params import HydraulicParams

MAX_SPEED = 100.0  # rad/s: the largest joint speed a reset accepts (the leg's own top speed is a few rad/s)
MAX_PRESSURE = 1e8  # Pa: the largest chamber pressure a reset accepts (6x the relief setting)


@jit
def _saturate(u: np.ndarray, out: np.ndarray) -> bool:
    """Clip commands ``u`` ((1, 2) or (N, 2)) to [-1, 1] into ``out`` (N, 2); False if any is not finite."""
    n = out.shape[0]
    for i in range(n):
        for j in range(2):
            v = u[i % u.shape[0], j]
            if not np.isfinite(v):
                return False
            out[i, j] = -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
    return True


@jit
def _shift(model_level: np.ndarray, pending: np.ndarray, new: np.ndarray) -> None:
    """Friction levels: the pending ones go to the model, the new ones become pending."""
    for i in range(pending.shape[0]):
        for j in range(pending.shape[1]):
            model_level[i, j] = pending[i, j]
            pending[i, j] = new[i, j]


def row_specs(nsim: int, params: object, effects: object) -> list[tuple[HydraulicParams, tuple[Effect, ...]]]:
    """(params, effects) per row from the shared or per-row forms of ``Engine``'s arguments, checked."""
    if params is None or isinstance(params, HydraulicParams):
        plist = [params or HydraulicParams()] * nsim
    else:
        plist = list(params)
        if len(plist) != nsim or not all(isinstance(p, HydraulicParams) for p in plist):
            raise ValueError(f"params must be one HydraulicParams or a sequence of nsim = {nsim} of them")
    items = (effects,) if isinstance(effects, Effect) else tuple(effects)
    if items and not isinstance(items[0], Effect) and not isinstance(items[0], (str, bytes)):
        if len(items) != nsim:
            raise ValueError(f"effects per row must be a sequence of nsim = {nsim} effect sets, got {len(items)}")
        elist = [effect_set(e, f"effects[{i}]") for i, e in enumerate(items)]
    else:
        elist = [effect_set(items)] * nsim
    return list(zip(plist, elist))


class Engine:
    """N simulations of one scene with per-row parameters and effects.

    Args:
      scene: ``"fixed"`` (leg on a table) or ``"slider"`` (vertical slider, foot contact).
      nsim: number of simulations, >= 1.
      params: one ``HydraulicParams`` for all rows, or a sequence of ``nsim``.
      effects: one effect set for all rows (a sequence of records of ``hyq_mj.engine.effects``), or a sequence of
        ``nsim`` effect sets, one per row.
      timestep: the MuJoCo step in s; 1 ms by default, a whole fraction of 1 ms for a finer reference.
      hydraulic_substeps: hydraulic integration steps per MuJoCo step.
      nthread: MuJoCo batch threads for N > 1 (default: one per CPU).
      mujoco_objects: for N = 1, an ``(MjModel, MjData)`` pair compiled from the scene's XML by the caller (a
        dm_control ``Physics``, say) to drive instead of loading the scene.
    """

    def __init__(
        self,
        scene: str = "fixed",
        nsim: int = 1,
        *,
        params: HydraulicParams | Sequence[HydraulicParams] | None = None,
        effects: Sequence[Effect] | Sequence[Sequence[Effect]] = (),
        timestep: float = CONTROL_TIMESTEP,
        hydraulic_substeps: int = 1,
        nthread: int | None = None,
        mujoco_objects: tuple[mujoco.MjModel, mujoco.MjData] | None = None,
    ) -> None:
        if not isinstance(scene, str):
            raise TypeError(f"scene must be a scene name ({', '.join(leg_model.SCENES)}), got {type(scene).__name__}"
                            " (pass parameters as params=...)")
        nsim = _validate.whole(nsim, "nsim", 1)
        if not (isinstance(timestep, numbers.Real) and not isinstance(timestep, bool) and timestep > 0):
            raise ValueError(f"timestep must be a number of seconds > 0, got {timestep!r}")
        ratio = CONTROL_TIMESTEP / float(timestep)
        if not (math.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
            raise ValueError(f"timestep must be 1 ms divided by a whole number, got {timestep!r} s")
        self.n_sub = _validate.whole(hydraulic_substeps, "hydraulic_substeps", 1)
        if nthread is not None:
            nthread = _validate.whole(nthread, "nthread", 1)
        if mujoco_objects is not None and nsim != 1:
            raise ValueError("mujoco_objects serves one simulation: nsim must be 1")
        specs = row_specs(nsim, params, effects)
        self.scene, self.nsim, self.timestep = scene, nsim, float(timestep)
        self.n_physics = int(round(ratio))
        if mujoco_objects is None:
            base, self.index = leg_model.load(scene)
        else:
            base = mujoco_objects[0]
            self.index = leg_model.LegIndex.of(base)
        base.opt.timestep = self.timestep
        self._check_model(base)
        substep = self.timestep / self.n_sub
        built: dict[tuple, Row] = {}  # rows with equal parameters and effects are built once
        spools: dict = {}  # and each valve's spool transition once
        for spec in specs:
            if spec not in built:
                built[spec] = build_row(*spec, closed_lengths=self.index.closed_length, substep=substep,
                                        spools=spools)
        self.rows: tuple[Row, ...] = tuple(built[spec] for spec in specs)
        for i, row in enumerate(self.rows):
            self._check_strokes(row, i)
        self.state = np.zeros((nsim, L.STATE_SIZE))
        self.packed = np.stack([r.packed for r in self.rows])
        self.command = np.zeros((nsim, 2))
        self._next_friction = np.zeros((nsim, 2))
        self._pending_friction = np.zeros((nsim, 2))
        if nsim == 1:
            self._init_single(base, None if mujoco_objects is None else mujoco_objects[1])
        else:
            self._init_batch(base, nthread)
        self.reset()
        self._check_coupling()

    def _check_coupling(self) -> None:
        """Refuse a parameter set whose oil columns the step cannot follow (at the rest state of each row)."""
        for i in range(self.nsim):
            model = self._row_models[i]
            data = self.data if self.batch is None else self._scratch[id(model)]
            omega = coupling.oil_column_frequencies(model, data, self.index, self.packed[i], self.state[i])
            coupling.check(omega, self.timestep, i, self.nsim)

    # ------------------------------------------------------------------------------------------------ set-up
    def _check_model(self, model: mujoco.MjModel) -> None:
        idx = self.index
        if list(idx.tendon) != [0, 1] or list(idx.actuator) != [0, 1] or model.nu != 2:
            raise ValueError("the scene must define exactly the two cylinder motors, on tendons 0 (hip) and 1 (knee)")

    def _check_strokes(self, row: Row, i: int) -> None:
        for j, name in enumerate(leg_model.JOINTS):
            stroke = row.params.cylinders[j].stroke
            if abs(self.index.stroke[j] - stroke) > 1e-9:
                where = "" if self.nsim == 1 else f" (row {i})"
                raise ValueError(f"CylinderParams.stroke ({stroke} m){where} differs from the {name} cylinder "
                                 f"tendon's range span in the MJCF ({self.index.stroke[j]:.6f} m)")

    def _write_fields(self, model: mujoco.MjModel, row: Row) -> None:
        """The row's MuJoCo-side parameters: viscous friction (implicit), moving mass, payload, friction level."""
        t = self.index.tendon
        model.tendon_damping[t] = row.damping
        model.tendon_armature[t] = row.armature
        model.tendon_frictionloss[t] = row.initial_friction
        if row.payload:
            model.body_mass[self.index.foot_body] += row.payload
            mujoco.mj_setConst(model, mujoco.MjData(model))

    def _init_single(self, model: mujoco.MjModel, data: mujoco.MjData | None) -> None:
        self.batch = None
        self.model = model
        self._write_fields(model, self.rows[0])
        self.data = mujoco.MjData(model) if data is None else data
        self._row_models = [model]
        # views into MuJoCo's memory that the compiled kernel reads and writes directly
        self._length = self.data.ten_length.reshape(1, -1)
        self._ctrl = self.data.ctrl.reshape(1, -1)
        self._friction = self.model.tendon_frictionloss.reshape(1, -1)
        self._qpos = self.data.qpos.reshape(1, -1)
        self._qvel = self.data.qvel.reshape(1, -1)
        self._warnings = self.data.warning.number.reshape(1, -1)
        # the arguments of every kernel call of the single path: arrays the kernel reads and writes in place
        self.kernel_args = (self.state, self.packed, self.command, self._length, self.timestep, self.n_sub,
                            self._ctrl, self._friction, self._warnings)

    def _init_batch(self, base: mujoco.MjModel, nthread: int | None) -> None:
        t = self.index.tendon
        first = self.rows[0]
        base.tendon_damping[t] = first.damping
        base.tendon_armature[t] = first.armature
        self.model = base
        self.data = None
        self.batch = mujoco.batch.Batch(base, nsim=self.nsim, **({} if nthread is None else {"nthread": nthread}))
        damping = np.stack([r.damping for r in self.rows])
        armature = np.stack([r.armature for r in self.rows])
        payload = np.array([r.payload for r in self.rows])
        # only the fields that differ between rows are expanded: each costs a copy per simulation and call
        if np.ptp(damping, axis=0).any():
            self.batch.expand("tendon_damping")[:, t] = damping
        if np.ptp(armature, axis=0).any():
            self.batch.expand("tendon_armature")[:, t] = armature
        if np.any(payload > 0):
            self.batch.expand("body_mass")[:, self.index.foot_body] += payload
            self.batch.set_const()
        self._friction = self.batch.expand("tendon_frictionloss")[:, : len(t)]
        # a model per distinct row, for the resets (computed on a scratch MjData, then copied into the batch)
        models: dict[tuple, mujoco.MjModel] = {}
        self._row_models = []
        for row in self.rows:
            key = (tuple(row.damping), tuple(row.armature), row.payload)
            if key not in models:
                model = copy.copy(base)
                self._write_fields(model, row)
                models[key] = model
            self._row_models.append(models[key])
        self._scratch = {id(m): mujoco.MjData(m) for m in models.values()}
        self._length = self.batch.bind("ten_length")
        self._ctrl = self.batch.bind("ctrl")
        self._qpos, self._qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self._time = self.batch.bind("time")
        self._warnings = np.zeros((self.nsim, 1), dtype=np.int32)

    # ------------------------------------------------------------------------------------------------ reset
    def reset(
        self,
        q: np.ndarray | None = None,
        dq: np.ndarray | None = None,
        *,
        pressures: np.ndarray | None = None,
        spool: np.ndarray | None = None,
        spool_velocity: np.ndarray | None = None,
    ) -> None:
        """Every row at rest (or at ``dq``) in joint position ``q``, valves centred (or at ``spool``).

        Every argument is checked before anything changes. Without ``pressures`` each row's chambers start at the
        pressures that hold the leg against gravity nearest to mid-supply pressure, the supply at its steady
        pressure with the valves closed.

        Args:
          q: (2,) for all rows or (N, 2): hip and knee angles, rad, inside the joint ranges; default the scene's
            ``home`` keyframe.
          dq: (2,) or (N, 2) joint velocities, rad/s, |dq| <= 100; default zero.
          pressures: (2, 2) or (N, 2, 2) chamber pressures [joint, A/B], Pa absolute, in (0, 1e8].
          spool: (2,) or (N, 2) spool positions, normalised, |z| <= 1.5; default centred.
          spool_velocity: (2,) or (N, 2) spool velocities, 1/s; default zero.
        """
        qs = self._rows_of(q, "q", "rad", (2,))
        dqs = self._rows_of(dq, "dq", "rad/s", (2,))
        ps = self._rows_of(pressures, "pressures", "Pa absolute", (2, 2))
        zs = self._rows_of(spool, "spool", "(normalised)", (2,))
        zds = self._rows_of(spool_velocity, "spool_velocity", "1/s", (2,))
        if qs is not None:
            lo, hi = self.index.joint_range[:, 0], self.index.joint_range[:, 1]
            for i, j in zip(*np.nonzero((qs < lo) | (qs > hi))):
                name = leg_model.JOINTS[j]
                where = "" if self.nsim == 1 else f" of row {i}"
                raise ValueError(f"q[{j}] ({name}){where} = {qs[i, j]:.4f} rad ({math.degrees(qs[i, j]):.1f}°) is "
                                 f"outside the joint range [{math.degrees(lo[j]):.0f}°, {math.degrees(hi[j]):.0f}°]")
        _bounded(dqs, "dq", MAX_SPEED, "rad/s")
        _bounded(zs, "spool", 1.5, "(normalised)")
        _bounded(zds, "spool_velocity", 1e4, "1/s")
        if ps is not None and not np.all((ps > 0) & (ps <= MAX_PRESSURE)):
            bad = ps[~((ps > 0) & (ps <= MAX_PRESSURE))].flat[0]
            raise ValueError(f"pressures must be absolute pressures in (0, {MAX_PRESSURE:g}] Pa, got {bad!r} Pa")
        # everything is valid: change the state
        if self.batch is not None:
            self.batch.reset()
            warmstart = self.batch.bind("qacc_warmstart")
        for i, row in enumerate(self.rows):
            model = self._row_models[i]
            data = self.data if self.batch is None else self._scratch[id(model)]
            if self.batch is None:
                self._friction[0] = row.initial_friction  # set before any forward pass builds the constraints
            self.state[i] = rest_state(
                model, data, self.index, row.params, q=None if qs is None else qs[i],
                dq=None if dqs is None else dqs[i], pressures=None if ps is None else ps[i],
                spool=None if zs is None else zs[i], spool_velocity=None if zds is None else zds[i])
            if self.batch is not None:
                self._qpos[i], self._qvel[i], self._ctrl[i] = data.qpos, data.qvel, data.ctrl
                warmstart[i] = data.qacc_warmstart
                self._time[i] = data.time
                self._friction[i] = row.initial_friction
        self.command[:] = 0.0
        # MuJoCo builds the friction constraint one step after a level is set, and the single path's level acts
        # one step later again: the batch keeps one step of levels in hand
        self._pending_friction[:] = self._friction

    def _rows_of(self, value: object, name: str, unit: str, shape: tuple[int, ...]) -> np.ndarray | None:
        """``value`` as (N, *shape) floats, from ``shape`` for all rows or (N, *shape); None stays None."""
        if value is None:
            return None
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            array = None
        if (array is None or np.asarray(value).dtype == bool or array.shape not in (shape, (self.nsim, *shape))
                or not np.all(np.isfinite(array))):
            forms = f"{shape}" + ("" if self.nsim == 1 else f" or ({self.nsim}, {', '.join(map(str, shape))})")
            raise ValueError(f"{name} must be finite numbers of shape {forms} in {unit}, got {value!r}")
        return np.broadcast_to(array, (self.nsim, *shape))

    # ------------------------------------------------------------------------------------------------ step
    def step(self, u: np.ndarray) -> None:
        """Advance every row one control step (1 ms) with valve commands ``u``, (2,) for all or (N, 2), in [-1, 1]
        (beyond saturates; non-finite or boolean commands are a ``ValueError``)."""
        command = np.asarray(u)
        if command.dtype == bool or command.dtype == object or command.shape not in ((2,), (self.nsim, 2)):
            raise ValueError(f"u must be finite valve commands of shape (2,) or ({self.nsim}, 2), got {u!r}")
        if not _saturate(command.astype(float, copy=False).reshape(-1, 2), self.command):
            raise ValueError(f"u must be finite valve commands, got {u!r}")
        self.advance()

    def advance(self) -> None:
        """One control step with the commands already in ``self.command`` (N, 2), saturated."""
        for _ in range(self.n_physics):
            if self.batch is None:
                mujoco.mj_step2(self.model, self.data)
                mujoco.mj_step1(self.model, self.data)
                bad = hydraulic_step(*self.kernel_args)
            else:
                self.batch.step(stage=mujoco.mjtStage.mjSTAGE_VEL)
                self._warnings = self.batch.warning[:, :, 1]
                bad = hydraulic_step(self.state, self.packed, self.command, self._length, self.timestep, self.n_sub,
                                     self._ctrl, self._next_friction, self._warnings)
                _shift(self._friction, self._pending_friction, self._next_friction)
            if bad >= 0:
                self.raise_blowup(bad)

    def raise_blowup(self, row: int) -> None:
        """Raise the ``BlowUpError`` that names what blew up in ``row``."""
        raise BlowUpError(describe(self, row))

    # ------------------------------------------------------------------------------------------------ read-outs
    @property
    def time(self) -> np.ndarray:
        """(N,) simulated time, s."""
        return np.array([self.data.time]) if self.batch is None else self._time.copy()

    @property
    def q(self) -> np.ndarray:
        """(N, 2) hip and knee angles, rad."""
        return self._qpos[:, self.index.qpos]

    @property
    def dq(self) -> np.ndarray:
        """(N, 2) hip and knee velocities, rad/s."""
        return self._qvel[:, self.index.dof]

    @property
    def qpos(self) -> np.ndarray:
        """(N, nq) MuJoCo's position vectors (copy)."""
        return self._qpos.copy()

    def field(self, column: int) -> np.ndarray:
        """(N, 2) a per-joint state column of ``layout`` for both joints."""
        return self.state[:, [column, L.JOINT_STATE + column]]

    def chambers(self, a: int, b: int) -> np.ndarray:
        """(N, 2, 2) per-chamber state columns ``a`` (chamber A) and ``b`` (chamber B) [row, joint, A/B]."""
        return self.state[:, [[a, b], [L.JOINT_STATE + a, L.JOINT_STATE + b]]]

    @property
    def cylinder_force(self) -> np.ndarray:
        """(N, 2) force each cylinder applies over the next step, N (copy)."""
        return np.array(self._ctrl[:, :2])


def _bounded(array: np.ndarray | None, name: str, limit: float, unit: str) -> None:
    if array is not None and np.any(np.abs(array) > limit):
        bad = array[np.abs(array) > limit].flat[0]
        raise ValueError(f"{name} must lie within ±{limit:g} {unit}, got {bad!r}")
