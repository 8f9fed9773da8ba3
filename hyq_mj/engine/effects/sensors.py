"""Sensor models: they act on a recorded ``Trajectory`` (a delay is a shift), never inside the step."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, ClassVar, Sequence

import numpy as np

from hyq_mj.engine.effects.base import Effect, Parameter
from hyq_mj.leg.scenes import CONTROL_TIMESTEP

if TYPE_CHECKING:
    from hyq_mj.engine.trajectory import Trajectory



def delayed(signal: np.ndarray, delay: float, dt: float = CONTROL_TIMESTEP) -> np.ndarray:
    """``signal`` (N, T, ...) as seen ``delay`` s late, ``y(t - delay)``: a shift along axis 1 with linear
    interpolation for a fractional delay; before the first sample the first value holds."""
    shift = delay / dt
    whole = int(np.floor(shift))
    frac = shift - whole
    t = signal.shape[1]
    idx = np.arange(t) - whole
    lo = np.clip(idx - 1, 0, t - 1)
    hi = np.clip(idx, 0, t - 1)
    return (1.0 - frac) * signal[:, hi] + frac * signal[:, lo]


@dataclasses.dataclass(frozen=True)
class SensorDelay(Effect):
    """A transport delay on every sensor (angles, velocities, pressures): acquisition, filtering, bus latency.
    ``y_measured(t) = y(t - delay)``, fractional delays interpolated linearly between samples."""

    NAME: ClassVar[str] = "sensor_delay"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "delay": Parameter("s", 0.0, 0.1, 1e-3, 0.0, shape="shared", doc="sensor transport delay"),
    }
    delay: float = 0.0

    def sense(self, trajectory: "Trajectory") -> "Trajectory":
        if self.delay == 0.0:
            return trajectory
        return dataclasses.replace(trajectory, q=delayed(trajectory.q, self.delay),
                                   dq=delayed(trajectory.dq, self.delay),
                                   pressures=delayed(trajectory.pressures, self.delay),
                                   supply_pressure=delayed(trajectory.supply_pressure, self.delay))


@dataclasses.dataclass(frozen=True)
class EncoderOffset(Effect):
    """A constant offset of each joint encoder, ``q_measured = q + offset`` (a zero set off by a tooth, a
    calibration error)."""

    NAME: ClassVar[str] = "encoder_offset"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "offset": Parameter("rad", -0.2, 0.2, 1e-3, 0.0, doc="encoder offset"),
    }
    offset: tuple[float, float] = (0.0, 0.0)

    def sense(self, trajectory: "Trajectory") -> "Trajectory":
        return dataclasses.replace(trajectory, q=trajectory.q + np.asarray(self.offset))


@dataclasses.dataclass(frozen=True)
class SensorNoise(Effect):
    """What real sensors add: encoder quantisation (``counts`` per revolution, 80,000 on the leg; 0 = none) and
    white Gaussian pressure-sensor noise of ``pressure_std`` Pa, drawn from ``seed`` (same seed, same noise)."""

    NAME: ClassVar[str] = "sensor_noise"
    PARAMETERS: ClassVar[dict[str, Parameter]] = {
        "pressure_std": Parameter("Pa", 0.0, 2e6, 1e4, 0.0, shape="shared", fit=False, doc="pressure noise std"),
        "counts": Parameter("1/rev", 0.0, 1e9, 8e4, 0.0, shape="shared", fit=False, doc="encoder counts"),
        "seed": Parameter("1", 0.0, 2.0**32 - 1, 1.0, 0.0, shape="shared", fit=False, doc="noise seed"),
    }
    pressure_std: float = 0.0
    counts: float = 0.0
    seed: float = 0.0

    def sense(self, trajectory: "Trajectory") -> "Trajectory":
        rng = np.random.default_rng(int(self.seed))
        q, p, ps = trajectory.q, trajectory.pressures, trajectory.supply_pressure
        if self.counts > 0:
            step = 2.0 * np.pi / self.counts
            q = np.round(q / step) * step
        if self.pressure_std > 0:
            p = p + rng.normal(0.0, self.pressure_std, p.shape)
            ps = ps + rng.normal(0.0, self.pressure_std, ps.shape)
        return dataclasses.replace(trajectory, q=q, pressures=p, supply_pressure=ps)


def encoder_offset(effects: Sequence[Effect]) -> np.ndarray:
    """(2,) the encoder offset (hip, knee) of a model's records, rad (0 without an ``EncoderOffset``)."""
    out = np.zeros(2)
    for e in effects:
        if isinstance(e, EncoderOffset):
            out += np.asarray(e.offset)
    return out
