"""The noise floor of a recording, estimated from the data itself: what a perfect model would still leave.

- Angles: the encoder's quantisation, 80,000 counts per revolution: step 2π/80000 rad, a uniform error of std
  step/√12. Whether the recorded angles sit on that grid (possibly with an offset) is checked from the phases of
  their distinct values; where they do not, the std of the angle over quiet stretches is taken if it is larger.
- Pressures: the sensors' noise, the std of the pressure over quiet stretches (valve commands near zero, both joints
  at rest) after removing a quadratic trend from every 50-sample chunk; the chunks' variances are pooled by their
  median (robust to the odd chunk with dynamics left in), corrected for the median of a χ² variable. Without quiet
  stretches, the second difference of the whole recording gives an upper bound.
- What a model at the floor leaves: its residual would be the sensor noise, so its NRMSE on a channel is the noise
  std over the channel's std (``nrmse``, the normalisation of MATLAB's ``goodnessOfFit``) or over its range
  (``nrmse_range``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.signal import savgol_filter
from scipy.stats import chi2

from hyq_mj.recordings.base import JOINTS, Recording

COUNTS_PER_REVOLUTION = 80_000
_UNITS = {"q": "rad", "p": "Pa", "slider_height": "m"}


@dataclasses.dataclass(frozen=True)
class EncoderGrid:
    """The encoder's quantisation and whether the recorded angles sit on it.

    Attributes:
      counts_per_revolution: counts per joint revolution.
      step: 2π / counts, rad.
      std: the quantisation error's std, step/√12, rad.
      on_grid: per joint (hip, knee), whether the distinct angles sit on the grid (resultant ≥ 0.9).
      offset: per joint, the grid's offset, counts in [-0.5, 0.5).
      resultant: per joint, the length of the mean phasor of the distinct angles on the grid (1: all on it, about
        1/√n for n values that ignore it).
      levels: per joint, the number of distinct angles the check saw (fewer than 8 leaves it undecided: off grid).
    """

    counts_per_revolution: int
    step: float
    std: float
    on_grid: tuple[bool, bool]
    offset: tuple[float, float]
    resultant: tuple[float, float]
    levels: tuple[int, int]


@dataclasses.dataclass(frozen=True)
class ChannelNoise:
    """The noise floor of one measured channel.

    Attributes:
      channel: ``q_hip``, ``q_knee``, ``p_hip_A`` ... ``p_knee_B``, ``p_supply`` or ``slider_height``.
      unit: ``rad``, ``Pa`` or ``m`` (SI, as ``std``).
      std: the noise std.
      method: how ``std`` was estimated, in words with the numbers used.
      signal_std: the channel's std over the recording.
      signal_range: the channel's range (max - min) over the recording.
      nrmse: std / signal_std: the NRMSE a model at the noise floor would leave (inf for a constant channel).
      nrmse_range: std / signal_range.
    """

    channel: str
    unit: str
    std: float
    method: str
    signal_std: float
    signal_range: float
    nrmse: float
    nrmse_range: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.std) and self.std >= 0):
            raise ValueError(f"ChannelNoise.std must be a finite number >= 0 {self.unit}, got {self.std!r}")


@dataclasses.dataclass(frozen=True)
class NoiseFloor:
    """The noise floor of a recording; every later judgement of a residual is relative to it.

    Attributes:
      channels: one ``ChannelNoise`` per measured channel, in ``Recording.channels()`` order.
      encoder: the encoder grid check.
      quiet: the quiet stretches used, (start, end) s.
      quiet_command: |u| at or below this counted as near zero (normalised).
      quiet_speed: |dq| at or below this counted as at rest, rad/s.
      notes: caveats (resampled data, few quiet samples).
    """

    channels: tuple[ChannelNoise, ...]
    encoder: EncoderGrid
    quiet: tuple[tuple[float, float], ...]
    quiet_command: float
    quiet_speed: float
    notes: tuple[str, ...] = ()

    @property
    def quiet_duration(self) -> float:
        """The quiet stretches' total length, s."""
        return float(sum(end - start for start, end in self.quiet))

    def channel(self, name: str) -> ChannelNoise:
        """The ``ChannelNoise`` of ``name``; ``KeyError`` naming the channels if there is none."""
        for channel in self.channels:
            if channel.channel == name:
                return channel
        raise KeyError(f"no channel {name!r} in the noise floor (it has {[c.channel for c in self.channels]})")

    def std(self, name: str) -> float:
        """The noise std of channel ``name``, SI units."""
        return self.channel(name).std

    def as_dict(self) -> dict[str, object]:
        """A JSON-ready form (infinite NRMSE as None)."""
        def finite(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {
            "channels": {c.channel: {"std": c.std, "unit": c.unit, "method": c.method, "signal_std": c.signal_std,
                                     "signal_range": c.signal_range, "nrmse": finite(c.nrmse),
                                     "nrmse_range": finite(c.nrmse_range)} for c in self.channels},
            "encoder": {"counts_per_revolution": self.encoder.counts_per_revolution, "step_rad": self.encoder.step,
                        "std_rad": self.encoder.std, "on_grid": dict(zip(JOINTS, self.encoder.on_grid)),
                        "offset_counts": dict(zip(JOINTS, self.encoder.offset)),
                        "resultant": dict(zip(JOINTS, self.encoder.resultant))},
            "quiet_s": [list(s) for s in self.quiet], "quiet_duration_s": self.quiet_duration,
            "quiet_command": self.quiet_command, "quiet_speed_rad_s": self.quiet_speed, "notes": list(self.notes),
        }


def encoder_grid(q: np.ndarray, *, counts_per_revolution: int = COUNTS_PER_REVOLUTION) -> EncoderGrid:
    """Check whether the angles ``q`` (T, 2) rad sit on the encoder's grid."""
    step = 2.0 * math.pi / counts_per_revolution
    on, offset, resultant, levels = [], [], [], []
    for j in range(2):
        distinct = np.unique(q[:, j])
        phasor = np.mean(np.exp(2j * math.pi * distinct / step))
        r = float(abs(phasor))
        on.append(bool(distinct.size >= 8 and r >= 0.9))
        offset.append(float(np.angle(phasor) / (2.0 * math.pi)) if r > 0 else 0.0)
        resultant.append(r)
        levels.append(int(distinct.size))
    return EncoderGrid(counts_per_revolution=counts_per_revolution, step=step, std=step / math.sqrt(12.0),
                       on_grid=(on[0], on[1]), offset=(offset[0], offset[1]),
                       resultant=(resultant[0], resultant[1]), levels=(levels[0], levels[1]))


def quiet_stretches(recording: Recording, *, quiet_command: float = 0.02, quiet_speed: float = 0.01,
                    min_quiet: float = 0.05, smoothing: float = 0.05) -> list[tuple[int, int]]:
    """Sample ranges [start, stop) where both valve commands are near zero and both joints at rest.

    The joint speeds come from a Savitzky-Golay differentiator (quadratic, ``smoothing`` s window) of the angles;
    each stretch is shortened by half a window at both ends and kept if it lasts ``min_quiet`` s or more.
    """
    dt = float(np.median(np.diff(recording.time)))
    window = max(5, int(round(smoothing / dt)) | 1)
    if len(recording) <= window:
        return []
    speed = savgol_filter(recording.q, window, 2, deriv=1, delta=dt, axis=0)
    quiet = np.all(np.abs(recording.u) <= quiet_command, axis=1) & np.all(np.abs(speed) <= quiet_speed, axis=1)
    edges = np.diff(np.concatenate([[0], quiet.astype(np.int8), [0]]))
    half = window // 2
    out = []
    for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
        start, stop = int(start) + half, int(stop) - half
        if (stop - start) * dt >= min_quiet:
            out.append((start, stop))
    return out


def detrended_std(values: np.ndarray, stretches: list[tuple[int, int]], *, chunk: int = 50) -> tuple[float, int]:
    """The noise std of ``values`` (T,) over ``stretches``: a quadratic removed from each ``chunk``-sample piece,
    the pieces' variances pooled by their median (χ²-corrected). Returns (std, number of pieces)."""
    pieces = [values[a + k * chunk:a + (k + 1) * chunk] for a, b in stretches for k in range((b - a) // chunk)]
    if not pieces:
        return math.nan, 0
    x = np.linspace(-1.0, 1.0, chunk)
    basis = np.column_stack([np.ones(chunk), x, x * x])
    residual = np.eye(chunk) - basis @ np.linalg.pinv(basis)
    r = np.stack(pieces) @ residual.T
    dof = chunk - 3
    variances = np.sum(r * r, axis=1) / dof
    return float(math.sqrt(np.median(variances) / (chi2.median(dof) / dof))), len(pieces)


def second_difference_std(values: np.ndarray) -> float:
    """An upper bound on the white-noise std of ``values`` (T,): the robust std (1.4826·MAD) of the second
    difference over √6."""
    d2 = np.diff(values, 2)
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))


def noise_floor(recording: Recording, *, counts_per_revolution: int = COUNTS_PER_REVOLUTION,
                quiet_command: float = 0.02, quiet_speed: float = 0.01, min_quiet: float = 0.05,
                chunk: int = 50) -> NoiseFloor:
    """The noise floor of ``recording`` (see the module's docstring).

    Args:
      recording: the recording.
      counts_per_revolution: the encoders' resolution.
      quiet_command: |u| (normalised) at or below which a valve counts as closed.
      quiet_speed: |dq| (rad/s) at or below which a joint counts as at rest.
      min_quiet: the shortest quiet stretch used, s.
      chunk: samples per detrended piece.
    """
    if not isinstance(recording, Recording):
        raise TypeError(f"noise_floor needs a Recording, got {type(recording).__name__}")
    if isinstance(counts_per_revolution, bool) or not isinstance(counts_per_revolution, int) or \
            counts_per_revolution < 1:
        raise ValueError(f"counts_per_revolution must be a whole number >= 1, got {counts_per_revolution!r}")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 8:
        raise ValueError(f"chunk must be a whole number of samples >= 8, got {chunk!r}")
    for name, value in (("quiet_command", quiet_command), ("quiet_speed", quiet_speed), ("min_quiet", min_quiet)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    grid = encoder_grid(recording.q, counts_per_revolution=counts_per_revolution)
    stretches = quiet_stretches(recording, quiet_command=quiet_command, quiet_speed=quiet_speed, min_quiet=min_quiet)
    quiet_s = sum(b - a for a, b in stretches) / recording.rate
    where = (f"{len(stretches)} quiet stretch(es), {quiet_s:.3g} s in all (|u| <= {quiet_command:g}, "
             f"|dq| <= {quiet_speed:g} rad/s)")
    notes = []
    if recording.metadata.resampled_from_hz is not None:
        notes.append(f"the recording was resampled from {recording.metadata.resampled_from_hz:.6g} Hz: interpolation "
                     "smooths the noise (std underestimated) and moves angles off the encoder grid")
    if 0 < quiet_s < 10 * chunk / recording.rate:
        notes.append(f"only {quiet_s:.3g} s of quiet data: the pressure noise estimates are rough")
    channels = []
    for name, values in recording.channels().items():
        unit = _UNITS["q" if name.startswith("q_") else "p" if name.startswith("p_") else "slider_height"]
        quiet_std, pieces = detrended_std(values, stretches, chunk=chunk)
        if name.startswith("q_"):
            j = JOINTS.index(name[2:])
            sits = "sit on the grid" if grid.on_grid[j] else "do not sit on the grid"
            base = (f"encoder quantisation: {counts_per_revolution} counts/rev, step {grid.step:.4g} rad, std "
                    f"step/√12 = {grid.std:.4g} rad; the angles {sits} (resultant {grid.resultant[j]:.3f} over "
                    f"{grid.levels[j]} distinct values, offset {grid.offset[j]:+.2f} counts)")
            std, method = grid.std, base
            if not grid.on_grid[j] and pieces and quiet_std > grid.std:
                std = quiet_std
                method = f"{base}; the detrended std over {where}, {quiet_std:.4g} rad, is larger and is taken"
        elif pieces:
            std = quiet_std
            method = f"std of the quadratic-detrended signal over {pieces} pieces of {chunk} samples in {where}"
        else:
            std = second_difference_std(values)
            method = (f"no quiet stretch ({where}): robust std of the second difference of the whole recording / √6, "
                      "an upper bound")
        signal_std, signal_range = float(np.std(values)), float(np.ptp(values))
        channels.append(ChannelNoise(
            channel=name, unit=unit, std=std, method=method, signal_std=signal_std, signal_range=signal_range,
            nrmse=std / signal_std if signal_std > 0 else math.inf,
            nrmse_range=std / signal_range if signal_range > 0 else math.inf))
    quiet = tuple((float(recording.time[a]), float(recording.time[b - 1])) for a, b in stretches)
    return NoiseFloor(channels=tuple(channels), encoder=grid, quiet=quiet, quiet_command=float(quiet_command),
                      quiet_speed=float(quiet_speed), notes=tuple(notes))
