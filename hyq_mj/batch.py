"""``BatchSimulator``: N simulations of one scene at once, MuJoCo on ``mujoco.batch.Batch``'s thread pool and the
hydraulics in the same compiled kernel as ``Simulator``, vectorised over N, with per-simulation parameters.

A batch of N equals N ``Simulator`` runs with the same parameters and commands (``tests/test_batch.py`` checks it to
1e-12): the MuJoCo step, the kernel and the timing of every quantity are the same. It is the engine for
identification and sweeps: give each simulation its own ``HydraulicParams`` (bulk modulus, friction, leakage ...)
and payload.
"""

from __future__ import annotations

import copy
from typing import Sequence

import mujoco
import mujoco.batch
import numpy as np

from hyq_mj import _validate
from hyq_mj import model as leg_model
from hyq_mj._jit import jit
from hyq_mj.effects.payload import add_payload
from hyq_mj.hydraulics import layout as L
from hyq_mj.hydraulics.kernel import hydraulic_step
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.simulator import CONTROL_TIMESTEP, Simulator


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


class BatchSimulator:
    """N leg simulations stepped together at 1 kHz.

    Args:
      scene: ``"fixed"`` or ``"slider"``.
      nsim: number of simulations, >= 1.
      params: one ``HydraulicParams`` for all, or a sequence of ``nsim``.
      payload: kg at the foot, one number or (nsim,) (see ``hyq_mj.effects.Payload``).
      nthread: MuJoCo batch threads (default: one per CPU).
    """

    def __init__(
        self,
        scene: str = "fixed",
        nsim: int = 1,
        *,
        params: HydraulicParams | Sequence[HydraulicParams] | None = None,
        payload: float | np.ndarray = 0.0,
        nthread: int | None = None,
    ) -> None:
        if isinstance(nsim, bool) or not isinstance(nsim, (int, np.integer)) or nsim < 1:
            raise ValueError(f"nsim must be a whole number >= 1, got {nsim!r}")
        nsim = int(nsim)
        if params is None or isinstance(params, HydraulicParams):
            params = [params or HydraulicParams()] * nsim
        params = list(params)
        if len(params) != nsim or not all(isinstance(p, HydraulicParams) for p in params):
            raise ValueError(f"params must be one HydraulicParams or a sequence of nsim = {nsim} of them")
        payload = np.broadcast_to(np.asarray(payload, dtype=float), (nsim,)).copy()
        if not np.all(np.isfinite(payload)) or np.any(payload < 0):
            raise ValueError(f"payload must be finite masses >= 0 kg, one or nsim = {nsim}, got {payload!r}")
        self.scene, self.nsim, self.params, self.payload = scene, nsim, tuple(params), payload
        self._base, self.index = leg_model.load(scene)
        self._base.opt.timestep = CONTROL_TIMESTEP
        t = self.index.tendon
        # fields shared by all simulations go into the model; only those that differ are expanded (each expanded
        # field costs a copy per simulation and call)
        damping = np.array([p.friction.viscous for p in params])
        armature = np.array([p.cylinder.moving_mass for p in params])
        self._base.tendon_damping[t] = damping[0]
        self._base.tendon_armature[t] = armature[0]
        if nthread is not None:
            nthread = _validate.whole(nthread, "nthread", 1)
        kwargs = {} if nthread is None else {"nthread": nthread}
        self.batch = mujoco.batch.Batch(self._base, nsim=nsim, **kwargs)
        if np.ptp(damping) > 0:
            self.batch.expand("tendon_damping")[:, t] = damping[:, None]
        if np.ptp(armature) > 0:
            self.batch.expand("tendon_armature")[:, t] = armature[:, None]
        if np.any(payload > 0):
            self.batch.expand("body_mass")[:, self.index.foot_body] += payload
            self.batch.set_const()
        self._frictionloss = self.batch.expand("tendon_frictionloss")[:, : len(t)]  # tendons 0, 1: the cylinders
        self._state = np.zeros((nsim, L.STATE_SIZE))
        self._params = np.stack([p.pack(closed_lengths=self.index.closed_length, substep=CONTROL_TIMESTEP)
                                 for p in params])
        self._command = np.zeros((nsim, 2))
        self._zeros = np.zeros((nsim, 4))
        self._next_friction = np.zeros((nsim, 2))
        self._pending_friction = np.zeros((nsim, 2))
        self._length = self.batch.bind("ten_length")
        self._ctrl = self.batch.bind("ctrl")
        self._qpos, self._qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self._time = self.batch.bind("time")
        self.reset()

    def reset(self, q: np.ndarray | None = None, dq: np.ndarray | None = None) -> None:
        """Every simulation at rest (or ``dq``) at ``q`` (rad, (2,) for all or (nsim, 2)), as ``Simulator.reset``."""
        qs = None if q is None else self._rows(q, "q", "rad")
        dqs = None if dq is None else self._rows(dq, "dq", "rad/s")
        if qs is not None:
            lo, hi = self.index.joint_range[:, 0], self.index.joint_range[:, 1]
            bad = np.flatnonzero(np.any((qs < lo) | (qs > hi), axis=1))
            if bad.size:
                raise ValueError(f"q of simulation {bad[0]} ({np.degrees(qs[bad[0]]).round(1)} deg) is outside the "
                                 f"joint ranges {np.degrees(self.index.joint_range).round(0).tolist()} deg")
        self.batch.reset()
        warmstart = self.batch.bind("qacc_warmstart")
        for i in range(self.nsim):
            # the single simulator's reset on a model with this simulation's parameters and payload
            model = copy.copy(self._base)
            add_payload(model, self.index.foot_body, self.payload[i])
            sim = Simulator(self.scene, self.params[i], mujoco_objects=(model, mujoco.MjData(model)))
            sim.reset(None if qs is None else qs[i], None if dqs is None else dqs[i])
            self._qpos[i], self._qvel[i], self._ctrl[i] = sim.data.qpos, sim.data.qvel, sim.data.ctrl
            warmstart[i] = sim.data.qacc_warmstart
            self._time[i] = sim.data.time
            self._state[i] = sim._state[0]
            self._frictionloss[i] = sim.model.tendon_frictionloss[self.index.tendon]
        # MuJoCo builds the friction constraint one step after the level is set, and the single simulator's level
        # acts one step later again (see hyq_mj.hydraulics.friction): keep one step of levels in hand.
        self._pending_friction[:] = self._frictionloss

    def _rows(self, value: np.ndarray, name: str, unit: str) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.shape not in ((2,), (self.nsim, 2)) or not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be finite, of shape (2,) or ({self.nsim}, 2), in {unit}; got shape "
                             f"{array.shape}")
        return np.broadcast_to(array, (self.nsim, 2))

    def step(self, u: np.ndarray) -> None:
        """Advance every simulation 1 ms with valve commands ``u``, (nsim, 2) or (2,) for all; beyond ±1 saturates."""
        command = np.asarray(u, dtype=float)
        if command.shape not in ((2,), (self.nsim, 2)) or not _saturate(command.reshape(-1, 2), self._command):
            raise ValueError(f"u must be finite valve commands of shape (2,) or ({self.nsim}, 2), got {u!r}")
        self.batch.step(stage=mujoco.mjtStage.mjSTAGE_VEL)
        hydraulic_step(self._state, self._params, self._command, self._length, self._zeros, self._zeros,
                       CONTROL_TIMESTEP, 1, self._ctrl, self._next_friction)
        _shift(self._frictionloss, self._pending_friction, self._next_friction)

    # ------------------------------------------------------------------------------------------------ read-outs
    @property
    def time(self) -> np.ndarray:
        """(nsim,) s."""
        return self._time.copy()

    @property
    def q(self) -> np.ndarray:
        """(nsim, 2) hip and knee angles, rad."""
        return self._qpos[:, self.index.qpos].copy()

    @property
    def dq(self) -> np.ndarray:
        """(nsim, 2) rad/s."""
        return self._qvel[:, self.index.dof].copy()

    @property
    def pressures(self) -> np.ndarray:
        """(nsim, 2, 2) chamber pressures [sim, joint, A/B], Pa absolute."""
        o = L.JOINT_STATE
        return self._state[:, [[L.PA, L.PB], [o + L.PA, o + L.PB]]]

    @property
    def supply_pressure(self) -> np.ndarray:
        """(nsim,) Pa absolute."""
        return self._state[:, L.PS].copy()

    @property
    def spool(self) -> np.ndarray:
        """(nsim, 2) normalised spool positions."""
        return self._state[:, [L.Z, L.JOINT_STATE + L.Z]]

    @property
    def cylinder_force(self) -> np.ndarray:
        """(nsim, 2) cylinder forces for the next step, N."""
        return np.array(self._ctrl)
