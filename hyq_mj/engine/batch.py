"""``BatchSimulator``: N simulations of one scene at once, the engine's N-row view.

MuJoCo runs on ``mujoco.batch.Batch``'s thread pool, the hydraulics in the same compiled kernel as ``Simulator``,
vectorised over N, each row with its own parameters and effects. A batch of N equals N ``Simulator`` runs with the
same parameters, effects and commands (``tests/test_batch.py`` checks it to 1e-12). It is the engine for
identification and sweeps.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from hyq_mj.engine import layout as L
from hyq_mj.engine.effects.base import Effect
from hyq_mj.engine.effects.payload import PayloadMass
from hyq_mj.engine.engine import CONTROL_TIMESTEP, Engine, row_specs
from hyq_mj.engine.rest import moment_indices
from hyq_mj.hydraulics.params import HydraulicParams


class BatchSimulator:
    """N leg simulations stepped together at 1 kHz; every read-out of ``Simulator`` with a leading N axis.

    Args:
      scene: ``"fixed"`` or ``"slider"``.
      nsim: number of simulations, >= 1.
      params: one ``HydraulicParams`` for all, or a sequence of ``nsim``.
      effects: one effect set for all rows, or ``nsim`` sets, one per row (``hyq_mj.engine.effects``).
      payload: kg at the foot, one number or (nsim,): shorthand for a ``PayloadMass`` effect per row.
      timestep: the MuJoCo step in s (1 ms divided by a whole number).
      hydraulic_substeps: hydraulic integration steps per MuJoCo step.
      nthread: MuJoCo batch threads (default: one per CPU).
    """

    def __init__(
        self,
        scene: str = "fixed",
        nsim: int = 1,
        *,
        params: HydraulicParams | Sequence[HydraulicParams] | None = None,
        effects: Sequence[Effect] | Sequence[Sequence[Effect]] = (),
        payload: float | np.ndarray = 0.0,
        timestep: float = CONTROL_TIMESTEP,
        hydraulic_substeps: int = 1,
        nthread: int | None = None,
    ) -> None:
        if isinstance(nsim, bool) or not isinstance(nsim, (int, np.integer)) or nsim < 1:
            raise ValueError(f"nsim must be a whole number >= 1, got {nsim!r}")
        nsim = int(nsim)
        try:
            payload = np.broadcast_to(np.asarray(payload, dtype=float), (nsim,)).copy()
        except ValueError:
            raise ValueError(f"payload must be one mass or nsim = {nsim} masses in kg, got {payload!r}") from None
        if not np.all(np.isfinite(payload)) or np.any(payload < 0):
            raise ValueError(f"payload must be finite masses >= 0 kg, one or nsim = {nsim}, got {payload!r}")
        specs = row_specs(nsim, params, effects)
        per_row = [e for _, e in specs]
        if np.any(payload > 0):
            if any(e.NAME == PayloadMass.NAME for row in per_row for e in row):
                raise ValueError("give the payload either as payload= or as a PayloadMass effect, not both")
            per_row = [row + ((PayloadMass(float(m)),) if m > 0 else ()) for row, m in zip(per_row, payload)]
        self.engine = Engine(scene, nsim, params=[p for p, _ in specs], effects=per_row, timestep=timestep,
                             hydraulic_substeps=hydraulic_substeps, nthread=nthread)
        self.scene, self.nsim, self.payload = scene, nsim, payload
        self.params = tuple(r.nominal for r in self.engine.rows)
        self.effects = tuple(r.effects for r in self.engine.rows)
        self.index = self.engine.index
        self.batch = self.engine.batch
        self._moment_at = moment_indices(self.engine.model, self.index)
        # a derived field, copied out after every call of the batch (bound now: a field bound between calls reads
        # zero until the next call)
        self._ten_J = None if self.batch is None else self.batch.bind("ten_J")

    def reset(self, q: np.ndarray | None = None, dq: np.ndarray | None = None, *, pressures: np.ndarray | None = None,
              spool: np.ndarray | None = None, spool_velocity: np.ndarray | None = None) -> None:
        """Every simulation at rest (or ``dq``) at ``q``, as ``Simulator.reset``; each argument is for all rows
        ((2,), (2, 2)) or per row ((nsim, 2), (nsim, 2, 2)): q rad, dq rad/s, pressures Pa absolute [joint, A/B],
        spool normalised, spool_velocity 1/s. Every argument is checked before anything changes."""
        self.engine.reset(q, dq, pressures=pressures, spool=spool, spool_velocity=spool_velocity)

    def step(self, u: np.ndarray) -> None:
        """Advance every simulation 1 ms with valve commands ``u``, (nsim, 2) or (2,) for all; beyond ±1 saturates."""
        self.engine.step(u)

    # ------------------------------------------------------------------------------------------------ read-outs
    @property
    def time(self) -> np.ndarray:
        """(nsim,) s."""
        return self.engine.time

    @property
    def q(self) -> np.ndarray:
        """(nsim, 2) hip and knee angles, rad."""
        return self.engine.q

    @property
    def dq(self) -> np.ndarray:
        """(nsim, 2) rad/s."""
        return self.engine.dq

    @property
    def pressures(self) -> np.ndarray:
        """(nsim, 2, 2) chamber pressures [sim, joint, A/B], Pa absolute."""
        return self.engine.chambers(L.PA, L.PB)

    @property
    def supply_pressure(self) -> np.ndarray:
        """(nsim,) Pa absolute."""
        return self.engine.state[:, L.PS].copy()

    @property
    def spool(self) -> np.ndarray:
        """(nsim, 2) normalised spool positions."""
        return self.engine.field(L.Z)

    @property
    def command(self) -> np.ndarray:
        """(nsim, 2) valve commands of the last step after saturation."""
        return self.engine.command.copy()

    @property
    def hydraulic_force(self) -> np.ndarray:
        """(nsim, 2) eq. 12's force, N."""
        return self.engine.field(L.FORCE)

    @property
    def cylinder_force(self) -> np.ndarray:
        """(nsim, 2) cylinder forces for the next step, N."""
        return self.engine.cylinder_force

    @property
    def dry_friction(self) -> np.ndarray:
        """(nsim, 2) a dynamic friction law's force, N (0 under the static law)."""
        return self.engine.field(L.DRY_FRICTION)

    @property
    def cylinder_length(self) -> np.ndarray:
        """(nsim, 2) pin-to-pin cylinder lengths, m."""
        return np.array(self.engine._length[:, self.index.tendon])

    @property
    def piston_position(self) -> np.ndarray:
        """(nsim, 2) m, 0 = fully retracted."""
        return self.cylinder_length - self.index.closed_length

    @property
    def hydraulics(self) -> tuple[HydraulicParams, ...]:
        """Per row, the parameters the step integrates: ``params`` as the effects change them."""
        return tuple(r.params for r in self.engine.rows)

    @property
    def lever_arm(self) -> np.ndarray:
        """(nsim, 2) signed lever arms dc/dq of the cylinders about their joints, m/rad, at the last step (after a
        reset of a batch of N > 1: those of MuJoCo's reset, until the first step)."""
        if self.batch is None:
            return self.engine.data.ten_J[self._moment_at][None].copy()
        return self._ten_J[:, self._moment_at].copy()

    @property
    def polarity(self) -> np.ndarray:
        """(nsim, 2) sign of dq/du per joint (see ``Simulator.polarity``)."""
        return np.sign(self.lever_arm)

    @property
    def joint_torque(self) -> np.ndarray:
        """(nsim, 2) cylinder torques about the joints, N·m: lever arm × force."""
        return self.lever_arm * self.cylinder_force

    @property
    def piston_velocity(self) -> np.ndarray:
        """(nsim, 2) mean piston speeds over the last step, m/s."""
        return self.engine.field(L.VELOCITY)

    @property
    def chamber_flows(self) -> np.ndarray:
        """(nsim, 2, 2) mean net inflows over the last step, m³/s."""
        return self.engine.chambers(L.FLOW_A, L.FLOW_B)

    @property
    def inflow_volumes(self) -> np.ndarray:
        """(nsim, 2, 2) cumulative net inflow volumes since reset, m³."""
        return self.engine.chambers(L.VOLUME_A, L.VOLUME_B)

    @property
    def supply_flows(self) -> np.ndarray:
        """(nsim, 2) flows drawn by the hip and knee valves over the last step, m³/s."""
        return self.engine.field(L.SUPPLY_FLOW)

    @property
    def relief_flow(self) -> np.ndarray:
        """(nsim,) mean relief-valve flow over the last step, m³/s."""
        return self.engine.state[:, L.RELIEF_FLOW].copy()
