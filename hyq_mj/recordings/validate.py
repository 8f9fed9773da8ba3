"""Validation of a stream as read from a file: every failure is a one-line ``RecordingError`` that names the file,
the column, the row, the value and the problem.

Checked, in order: at least two rows; time finite, strictly increasing, at a plausible rate (10 Hz to 100 kHz,
else the unit is questioned) and without gaps (a step over 5× the median); no infinite values; runs of missing
values (NaN or empty cells) of at most 3 samples, which are filled (measurements linearly, commands held) and noted;
angles within the joint range ± 15°, with angles in degrees detected from their magnitude and named as such;
commands within [-1, 1] ± 5 %, with volts detected; absolute pressures not negative, not above 1000 bar, with a
median not below half an atmosphere (gauge readings or another unit are named); slider height within ±2 m.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hyq_mj.recordings.columns import ColumnMap, Spec
from hyq_mj.recordings.table import Column, Stream


@dataclasses.dataclass(frozen=True)
class Limits:
    """What validation accepts.

    Attributes:
      joint_range: (2, 2) [joint, low/high] rad (``hyq_mj.leg.scenes.load(scene)[1].joint_range``).
      angle_margin: how far beyond the joint range an angle may lie, rad.
      command_tolerance: how far beyond ±1 a normalised command may lie.
      max_nan_run: the longest run of missing values that is filled, samples.
      gap_factor: a time step longer than this many median steps is a gap.
      step_range: (shortest, longest) plausible median time step, s.
      max_pressure: Pa absolute.
      min_median_pressure: the lowest plausible median of a pressure channel, Pa absolute.
      max_height: the largest plausible |slider height|, m.
    """

    joint_range: np.ndarray
    angle_margin: float = math.radians(15.0)
    command_tolerance: float = 0.05
    max_nan_run: int = 3
    gap_factor: float = 5.0
    step_range: tuple[float, float] = (1e-5, 0.1)
    max_pressure: float = 1e8
    min_median_pressure: float = 5e4
    max_height: float = 2.0

    def __post_init__(self) -> None:
        joint_range = np.array(self.joint_range, dtype=float)
        if joint_range.shape != (2, 2) or not np.all(np.isfinite(joint_range)) or \
                not np.all(joint_range[:, 0] < joint_range[:, 1]):
            raise ValueError(f"Limits.joint_range must be (2, 2) finite [joint, low/high] rad, got {self.joint_range!r}")
        joint_range.flags.writeable = False
        object.__setattr__(self, "joint_range", joint_range)
        for name in ("angle_margin", "command_tolerance", "gap_factor", "max_pressure", "min_median_pressure",
                     "max_height"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"Limits.{name} must be a finite number >= 0, got {value!r}")
        if isinstance(self.max_nan_run, bool) or not isinstance(self.max_nan_run, int) or self.max_nan_run < 0:
            raise ValueError(f"Limits.max_nan_run must be a whole number >= 0, got {self.max_nan_run!r}")


def limits_for(scene: str | None) -> Limits:
    """The default limits with the joint range of ``scene`` (``"fixed"`` if unknown)."""
    from hyq_mj.leg.scenes import load

    return Limits(joint_range=load(scene or "fixed")[1].joint_range)


def check(stream: Stream, colmap: ColumnMap, limits: Limits, notes: list[str]) -> Stream:
    """Validate ``stream`` and return it with short runs of missing values filled (noted in ``notes``).

    Raises ``RecordingError`` at the first problem found.
    """
    n = stream.time.values.shape[0]
    if n < 2:
        raise stream.error(None, None, f"{'no' if n == 0 else 'only one'} data row; a recording needs at least two")
    _time(stream, limits)
    filled: dict[str, np.ndarray] = {}
    for column in stream.columns:
        values = _missing(stream, column, limits, notes)
        if values is not column.values:
            filled[column.key] = values
    stream = stream.replace_values(filled) if filled else stream
    for column in stream.columns:
        if column.kind == "angle":
            _angle(stream, column, colmap, limits)
        elif column.kind == "command":
            _command(stream, column, colmap, limits)
        elif column.kind == "pressure":
            _pressure(stream, column, colmap, limits)
        elif column.kind == "length":
            _length(stream, column, limits)
    return stream


def _time(stream: Stream, limits: Limits) -> None:
    time = stream.time
    bad = ~np.isfinite(time.values)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise stream.error(time, i, "the time is missing or not finite")
    step = np.diff(time.values)
    if np.any(step <= 0):
        i = int(np.argmax(step <= 0)) + 1
        how = "repeats" if step[i - 1] == 0 else "goes back"
        raise stream.error(time, i, f"time {how}: the row before holds {time.raw[i - 1]:.9g} {time.unit}; time must "
                                    "increase strictly")
    median = float(np.median(step))
    low, high = limits.step_range
    if not low <= median <= high:
        raise stream.error(time, None, f"the median time step is {median:.6g} s ({1 / median:.6g} Hz), implausible "
                                       f"for a leg recording (between {low:g} and {high:g} s); is the time unit right? "
                                       f"it is read as {time.unit}")
    gaps = step > limits.gap_factor * median
    if np.any(gaps):
        i = int(np.argmax(gaps)) + 1
        raise stream.error(time, i, f"gap of {step[i - 1]:.6g} s before this row (the median step is {median:.6g} s, "
                                    f"gaps over {limits.gap_factor:g}x are not bridged): split the recording or fill it")


def _missing(stream: Stream, column: Column, limits: Limits, notes: list[str]) -> np.ndarray:
    values = column.values
    infinite = np.isinf(values)
    if np.any(infinite):
        raise stream.error(column, int(np.argmax(infinite)), "not finite")
    nan = np.isnan(values)
    if not np.any(nan):
        return values
    if np.all(nan):
        raise stream.error(column, None, "holds no numbers (every value is missing or NaN)")
    edges = np.diff(np.concatenate([[0], nan.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    longest = int(np.argmax(stops - starts))
    if stops[longest] - starts[longest] > limits.max_nan_run:
        first, last = int(starts[longest]), int(stops[longest]) - 1
        raise stream.error(column, first, f"{last - first + 1} missing (NaN or empty) values in a row, up to "
                                          f"{stream.row(last)}; at most {limits.max_nan_run} are filled", value=False)
    index = np.arange(values.shape[0])
    if column.kind == "command" or column.kind == "extra":
        good = np.flatnonzero(~nan)
        source = good[np.clip(np.searchsorted(good, index, side="right") - 1, 0, len(good) - 1)]
        out = values[source]
        how = "held from the sample before"
    else:
        out = np.interp(index, index[~nan], values[~nan])
        how = "linearly interpolated"
    notes.append(f"{column.label}: {int(nan.sum())} missing value(s) in {len(starts)} run(s), first at "
                 f"{stream.row(int(starts[0]))}, {how}")
    return out


def _degrees(colmap: ColumnMap, key: str, raw: np.ndarray) -> np.ndarray:
    spec = colmap.specs[key]
    specs = dict(colmap.specs)
    specs[key] = Spec(key=key, name=spec.name, unit="deg")
    return dataclasses.replace(colmap, specs=specs).to_si(key, raw)


def _angle(stream: Stream, column: Column, colmap: ColumnMap, limits: Limits) -> None:
    j = 0 if "hip" in column.key else 1
    low, high = limits.joint_range[j] + np.array([-limits.angle_margin, limits.angle_margin])
    outside = (column.values < low) | (column.values > high)
    if not np.any(outside):
        return
    i = int(np.argmax(outside))
    joint = "hip" if j == 0 else "knee"
    lo_deg, hi_deg = np.degrees(limits.joint_range[j])
    problem = (f"far outside the {joint} range {lo_deg:.0f}...{hi_deg:.0f}° by more than "
               f"{math.degrees(limits.angle_margin):.0f}°")
    if colmap.specs[column.key].unit == "rad":
        as_degrees = _degrees(colmap, column.key, column.raw)
        if np.all((as_degrees >= low) & (as_degrees <= high)):
            raise stream.error(column, i, f"{problem}; the column looks like degrees (read as degrees it lies in the "
                                          f"range): say so in the column map, e.g. {{\"units\": {{\"angle\": \"deg\"}}}}; "
                                          "nothing is converted without it")
        if joint == "hip" and colmap.angle_convention == "model":
            paper = as_degrees - math.pi / 2
            if np.all((paper >= low) & (paper <= high)):
                raise stream.error(column, i, f"{problem}; the column looks like degrees from the horizontal (the "
                                              "paper's convention): say so in the column map, {\"units\": {\"angle\": "
                                              "\"deg\"}, \"angle_convention\": \"paper\"}")
    raise stream.error(column, i, f"{problem} (the map reads {colmap.unit(column.key)}, "
                                  f"{colmap.angle_convention} convention)")


def _command(stream: Stream, column: Column, colmap: ColumnMap, limits: Limits) -> None:
    outside = np.abs(column.values) > 1.0 + limits.command_tolerance
    if not np.any(outside):
        return
    i = int(np.argmax(outside))
    hint = ""
    if colmap.specs[column.key].unit == "normalised" and np.max(np.abs(column.raw)) <= 10.0 * (
            1.0 + limits.command_tolerance):
        hint = ("; the column looks like volts (±10 V): say so in the column map, {\"units\": {\"command\": \"V\"}, "
                "\"command_full_scale_V\": 10}")
    raise stream.error(column, i, f"valve command beyond ±1 (normalised, {limits.command_tolerance:.0%} tolerance) "
                                  f"as read ({colmap.unit(column.key)}){hint}")


def _pressure(stream: Stream, column: Column, colmap: ColumnMap, limits: Limits) -> None:
    spec = colmap.specs[column.key]
    negative = column.values < 0
    if np.any(negative):
        i = int(np.argmax(negative))
        if spec.reference == "absolute":
            hint = ("; a gauge sensor? say so in the column map, {\"pressure_reference\": \"gauge\"}"
                    if np.min(column.values) > -2e5 else "")
            raise stream.error(column, i, f"negative absolute pressure ({spec.unit}){hint}")
        raise stream.error(column, i, f"below vacuum: {column.values[i]:.6g} Pa absolute after adding the "
                                      f"atmosphere ({colmap.atmosphere:g} Pa) to the gauge reading")
    high = column.values > limits.max_pressure
    if np.any(high):
        i = int(np.argmax(high))
        raise stream.error(column, i, f"above {limits.max_pressure / 1e5:g} bar ({column.values[i]:.6g} Pa), "
                                      f"implausible; is the unit right? it is read as {colmap.unit(column.key)}")
    median = float(np.median(column.values))
    if median < limits.min_median_pressure:
        top = float(np.max(np.abs(column.raw)))
        guess = "MPa" if top <= 40 else "bar" if top <= 400 else "kPa" if top <= 40000 else "gauge"
        raise stream.error(column, None, f"the median pressure is {median:.6g} Pa absolute, below "
                                         f"{limits.min_median_pressure / 1e5:g} bar: implausible for a hydraulic "
                                         f"chamber; the unit looks like {guess} (it is read as "
                                         f"{colmap.unit(column.key)}): give it in the column map")


def _length(stream: Stream, column: Column, limits: Limits) -> None:
    outside = np.abs(column.values) > limits.max_height
    if np.any(outside):
        raise stream.error(column, int(np.argmax(outside)), f"slider height beyond ±{limits.max_height:g} m; is the "
                                                            f"unit right? it is read as {column.unit}")
