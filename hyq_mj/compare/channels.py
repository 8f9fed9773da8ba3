"""The measured channels a replay is judged on, as one (T, C) matrix with their noise floor."""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.engine.trajectory import Trajectory
from hyq_mj.recordings.base import Recording
from hyq_mj.recordings.noise import NoiseFloor

ANGLES = ("q_hip", "q_knee")
PRESSURES = ("p_hip_A", "p_hip_B", "p_knee_A", "p_knee_B")
SUPPLY = "p_supply"
MIN_SIGMA = {"rad": 1e-7, "Pa": 100.0}  # the smallest noise std used as a weight (noise-free data)


@dataclasses.dataclass(frozen=True)
class Observations:
    """The channels of a recording that a simulation predicts: the angles, and where measured the four chamber
    pressures and the supply pressure.

    Attributes:
      recording: the recording.
      floor: its noise floor.
      names: the C channel names, in ``Recording.channels()`` order.
      values: (T, C) the measured values, SI units.
      sigma: (C,) their noise std (the floor's, at least ``MIN_SIGMA``).
      units: (C,) ``"rad"`` or ``"Pa"``.
      weight: (T, C) each sample's weight in a fit: 1, except for an angle that rests on one encoder level for
        n samples, whose samples get 1/√n each. Their quantisation error is one error repeated n times, not n
        independent ones: counted n times, it outweighed the pressures a hundred to one in a window whose joint
        came to rest in the head, and the fit bent the pressures (by 3.5 of their mean's std) to put the
        resting angle in the middle of its step.
    """

    recording: Recording
    floor: NoiseFloor
    names: tuple[str, ...]
    values: np.ndarray
    sigma: np.ndarray
    units: tuple[str, ...]
    weight: np.ndarray

    @classmethod
    def of(cls, recording: Recording, floor: NoiseFloor) -> "Observations":
        channels = recording.channels()
        names = tuple(n for n in (*ANGLES, *PRESSURES, SUPPLY) if n in channels)
        units = tuple("rad" if n.startswith("q_") else "Pa" for n in names)
        sigma = np.array([max(floor.std(n), MIN_SIGMA[u]) for n, u in zip(names, units)])
        values = np.column_stack([channels[n] for n in names])
        weight = np.ones_like(values)
        for name in ANGLES:
            c = names.index(name)
            weight[:, c] = 1.0 / np.sqrt(run_lengths(values[:, c]))
        for array in (values, sigma, weight):
            array.flags.writeable = False
        return cls(recording=recording, floor=floor, names=names, values=values, sigma=sigma, units=units,
                   weight=weight)

    @property
    def has_pressures(self) -> bool:
        return self.recording.pressures is not None

    @property
    def has_supply(self) -> bool:
        return self.recording.supply_pressure is not None

    def from_state(self, x: np.ndarray) -> np.ndarray:
        """(R, C) the channels of start states ``x`` (R, 9)."""
        parts = [x[:, 0:2]]
        if self.has_pressures:
            parts.append(x[:, 4:8])
        if self.has_supply:
            parts.append(x[:, 8:9])
        return np.concatenate(parts, axis=1)

    def from_trajectory(self, traj: Trajectory) -> np.ndarray:
        """(R, n, C) the channels of a simulated trajectory."""
        parts = [traj.q]
        if self.has_pressures:
            parts.append(traj.pressures.reshape(traj.nsim, traj.nstep, 4))
        if self.has_supply:
            parts.append(traj.supply_pressure[..., None])
        return np.concatenate(parts, axis=2)



def run_lengths(values: np.ndarray) -> np.ndarray:
    """(T,) the length of the run of equal consecutive samples each sample of ``values`` (T,) belongs to."""
    edges = np.concatenate([[0], np.flatnonzero(np.diff(values) != 0) + 1, [values.size]])
    return np.repeat(np.diff(edges), np.diff(edges)).astype(float)
