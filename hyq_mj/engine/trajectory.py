"""``Trajectory``: what a rollout recorded, every read-out as an (N, T, ...) array, sampled after each step."""

from __future__ import annotations

import dataclasses

import numpy as np

SENSED = ("q", "dq", "pressures", "supply_pressure")  # the channels a sensor model acts on


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """N simulations over T control steps (1 ms), SI units, sampled after every step.

    Attributes:
      time: (N, T) s.
      command: (N, T, 2) valve commands applied over each step, after saturation, in [-1, 1].
      q, dq: (N, T, 2) joint angles (rad) and velocities (rad/s).
      pressures: (N, T, 2, 2) chamber pressures [joint, A/B], Pa absolute.
      supply_pressure: (N, T) Pa absolute.
      spool: (N, T, 2) normalised spool positions.
      hydraulic_force: (N, T, 2) eq. 12's force, N.
      cylinder_force: (N, T, 2) the force each cylinder applies over the next step, N (hydraulic force less a
        dynamic friction law's force).
      piston_velocity: (N, T, 2) mean piston speeds over the step, m/s.
      chamber_flows: (N, T, 2, 2) mean net inflows over the step, m³/s.
      relief_flow: (N, T) m³/s.
      qpos: (N, T, nq) MuJoCo's whole position vector (the slider and foot spring too).
    """

    time: np.ndarray
    command: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    pressures: np.ndarray
    supply_pressure: np.ndarray
    spool: np.ndarray
    hydraulic_force: np.ndarray
    cylinder_force: np.ndarray
    piston_velocity: np.ndarray
    chamber_flows: np.ndarray
    relief_flow: np.ndarray
    qpos: np.ndarray

    @property
    def nsim(self) -> int:
        return self.time.shape[0]

    @property
    def nstep(self) -> int:
        return self.time.shape[1]

    def rows(self, ids: slice | np.ndarray | list[int]) -> "Trajectory":
        """The trajectories of rows ``ids`` (copies)."""
        return dataclasses.replace(self, **{f.name: getattr(self, f.name)[ids].copy()
                                            for f in dataclasses.fields(self)})

    @staticmethod
    def concatenate(parts: list["Trajectory"]) -> "Trajectory":
        """The rows of ``parts`` stacked in order (same T)."""
        return Trajectory(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                             for f in dataclasses.fields(Trajectory)})
