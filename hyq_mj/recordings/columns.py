"""The column and unit map: which column (or topic) of a lab's file holds which quantity, in which unit.

The canonical names are those of the CSV that ``python -m hyq_mj.run`` writes (``hyq_mj.experiments.outputs.CSV_COLUMNS``) plus
``slider_height_m``; without a map a file must use them, in SI units, absolute pressures, model convention. A map
comes from a JSON sidecar beside the file (``<file>.json``, e.g. ``lab.csv.json``) or from a dict passed to ``load``::

    {
      "columns": {"time_s": "t", "q_hip_rad": "hip", "u_hip": {"name": "hip_valve", "unit": "V"}},
      "units": {"time": "ms", "angle": "deg", "pressure": "bar", "command": "V", "length": "mm"},
      "pressure_reference": "gauge",
      "atmospheric_pressure_Pa": 100000.0,
      "command_full_scale_V": 10.0,
      "angle_convention": "model",
      "delimiter": ";",
      "topics": {"joint_states": "/leg/joint_states", "pressures": {"topic": "/leg/p", "unit": "bar"}},
      "joint_names": ["hip", "knee"],
      "metadata": {"scene": "fixed", "controller": "pid", "gains": {}, "sensors": ["..."]}
    }

Every key is optional. ``units`` gives the unit of each kind of quantity, a column's own ``unit`` (and, for a
pressure, ``reference``) overrides it. ``angle_convention`` ``"paper"`` reads hip angles from the horizontal
(``hyq_mj.leg.conventions``). ``topics`` and ``joint_names`` are for bags (``hyq_mj.recordings.rosbag``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import types
from collections.abc import Mapping

import numpy as np

from hyq_mj.recordings.errors import RecordingError

FIELDS: Mapping[str, str] = types.MappingProxyType({
    "time_s": "time",
    "ref_hip_rad": "angle", "ref_knee_rad": "angle",
    "q_hip_rad": "angle", "q_knee_rad": "angle",
    "u_hip": "command", "u_knee": "command",
    "p_hip_A_Pa": "pressure", "p_hip_B_Pa": "pressure", "p_knee_A_Pa": "pressure", "p_knee_B_Pa": "pressure",
    "p_supply_Pa": "pressure",
    "slider_height_m": "length",
})
"""Canonical name -> kind of quantity."""

REQUIRED = ("time_s", "q_hip_rad", "q_knee_rad", "u_hip", "u_knee")
GROUPS: Mapping[str, tuple[str, ...]] = types.MappingProxyType({
    "reference": ("ref_hip_rad", "ref_knee_rad"),
    "pressures": ("p_hip_A_Pa", "p_hip_B_Pa", "p_knee_A_Pa", "p_knee_B_Pa"),
    "supply": ("p_supply_Pa",),
    "slider": ("slider_height_m",),
})
"""Optional groups: all of a group's columns or none."""

SI_UNIT: Mapping[str, str] = types.MappingProxyType(
    {"time": "s", "angle": "rad", "command": "normalised", "pressure": "Pa", "length": "m"})

_FACTORS: Mapping[str, Mapping[str, float]] = types.MappingProxyType({
    "time": types.MappingProxyType({"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}),
    "angle": types.MappingProxyType({"rad": 1.0, "deg": math.pi / 180.0}),
    "command": types.MappingProxyType({"normalised": 1.0, "V": math.nan}),  # V: divided by the full scale
    "pressure": types.MappingProxyType(
        {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5, "mbar": 1e2, "psi": 6894.757293168361}),
    "length": types.MappingProxyType({"m": 1.0, "cm": 1e-2, "mm": 1e-3}),
})
_ALIASES: Mapping[str, str] = types.MappingProxyType({
    "sec": "s", "second": "s", "seconds": "s", "µs": "us", "μs": "us",
    "radian": "rad", "radians": "rad", "degree": "deg", "degrees": "deg", "°": "deg",
    "normalized": "normalised", "1": "normalised", "volt": "V", "volts": "V", "v": "V",
    "pa": "Pa", "kpa": "kPa", "mpa": "MPa",
})

ROLES: Mapping[str, tuple[str, ...]] = types.MappingProxyType({
    "joint_states": ("q_hip_rad", "q_knee_rad"),
    "command": ("u_hip", "u_knee"),
    "pressures": GROUPS["pressures"],
    "supply": GROUPS["supply"],
    "reference": GROUPS["reference"],
    "slider": GROUPS["slider"],
})
"""Bag topic roles -> the canonical fields each carries, in the order of a message's array."""

DEFAULT_TOPICS: Mapping[str, str] = types.MappingProxyType({
    "joint_states": "/joint_states",
    "command": "/hyq/valve_command",
    "pressures": "/hyq/chamber_pressures",
    "supply": "/hyq/supply_pressure",
    "reference": "/hyq/reference",
    "slider": "/hyq/slider_height",
})
"""Default topic of each role. ``joint_states``: sensor_msgs/JointState, positions of the joints named
``joint_names`` (default ``hip``, ``knee``), rad. ``command``: [hip, knee] valve commands, normalised. ``pressures``:
[hip A, hip B, knee A, knee B], Pa absolute. ``supply``: Pa absolute. ``reference``: [hip, knee] rad (or a
JointState). ``slider``: m. Arrays as std_msgs/Float64MultiArray (or Float32MultiArray), scalars as std_msgs/Float64
(or a one-element array)."""

ATMOSPHERE = 1.0e5  # Pa: the model's atmospheric (tank) pressure, added to gauge readings unless the map says

_KEYS = frozenset({"columns", "units", "pressure_reference", "atmospheric_pressure_Pa", "command_full_scale_V",
                   "angle_convention", "delimiter", "topics", "joint_names", "metadata"})
_REFERENCES = ("absolute", "gauge")


@dataclasses.dataclass(frozen=True)
class Spec:
    """Where one canonical quantity is found and how it is read.

    Attributes:
      key: the canonical name (``FIELDS``).
      name: the column's name in the file (for a bag, the canonical name).
      unit: the file's unit, one of the units known for the quantity's kind.
      reference: ``"absolute"`` or ``"gauge"`` (pressures; ``"absolute"`` for the others).
    """

    key: str
    name: str
    unit: str
    reference: str = "absolute"


@dataclasses.dataclass(frozen=True)
class ColumnMap:
    """A validated column and unit map (see the module's docstring for the JSON form).

    Attributes:
      specs: canonical name -> ``Spec``, for every canonical quantity.
      named: the canonical names the map names explicitly (a missing explicit column is an error even if optional).
      atmosphere: Pa, added to gauge pressures.
      command_full_scale: V that correspond to a normalised command of 1.
      angle_convention: ``"model"`` or ``"paper"`` (hip from the horizontal).
      delimiter: the CSV delimiter, or None to detect it from the header.
      topics: bag role -> topic name (``DEFAULT_TOPICS`` where not given).
      named_topics: the roles the map names explicitly (their topic must be in the bag).
      joint_names: (hip, knee) names in a sensor_msgs/JointState.
      metadata: the map's ``metadata`` object (scene, controller, gains, sensors), read-only.
      origin: where the map came from, for messages (``"the defaults"``, ``"sidecar lab.csv.json"``, ...).
    """

    specs: Mapping[str, Spec]
    named: frozenset[str] = frozenset()
    atmosphere: float = ATMOSPHERE
    command_full_scale: float = 10.0
    angle_convention: str = "model"
    delimiter: str | None = None
    topics: Mapping[str, str] = dataclasses.field(default_factory=lambda: DEFAULT_TOPICS)
    named_topics: frozenset[str] = frozenset()
    joint_names: tuple[str, str] = ("hip", "knee")
    metadata: Mapping[str, object] = dataclasses.field(default_factory=lambda: types.MappingProxyType({}))
    origin: str = "the defaults"

    def __post_init__(self) -> None:
        if set(self.specs) != set(FIELDS):
            raise ValueError(f"ColumnMap.specs must name every canonical field {sorted(FIELDS)}")
        if not (math.isfinite(self.atmosphere) and self.atmosphere >= 0):
            raise ValueError(f"ColumnMap.atmosphere must be a finite number >= 0 Pa, got {self.atmosphere!r}")
        if not (math.isfinite(self.command_full_scale) and self.command_full_scale > 0):
            raise ValueError(f"ColumnMap.command_full_scale must be a finite number > 0 V, got "
                             f"{self.command_full_scale!r}")
        if self.angle_convention not in ("model", "paper"):
            raise ValueError(f"ColumnMap.angle_convention must be 'model' or 'paper', got {self.angle_convention!r}")

    def unit(self, key: str) -> str:
        """The file's unit of ``key`` as messages write it (``"bar gauge"``, ``"deg"``, ``"V"``)."""
        spec = self.specs[key]
        return spec.unit + (" gauge" if spec.reference == "gauge" else "")

    def to_si(self, key: str, raw: np.ndarray) -> np.ndarray:
        """(N,) values of ``key`` as the file gives them -> SI units, absolute pressure, model convention."""
        from hyq_mj.leg.conventions import HIP_OFFSET

        spec = self.specs[key]
        kind = FIELDS[key]
        raw = np.asarray(raw, dtype=float)
        if kind == "command" and spec.unit == "V":
            return raw / self.command_full_scale
        values = raw * _FACTORS[kind][spec.unit]
        if kind == "pressure" and spec.reference == "gauge":
            values = values + self.atmosphere
        if kind == "angle" and self.angle_convention == "paper" and key in ("q_hip_rad", "ref_hip_rad"):
            values = values - HIP_OFFSET
        return values

    def from_si(self, key: str, values: np.ndarray) -> np.ndarray:
        """The inverse of ``to_si``: SI values -> the file's unit (for messages)."""
        one, zero = self.to_si(key, np.array([1.0])), self.to_si(key, np.array([0.0]))
        return (np.asarray(values, dtype=float) - zero[0]) / (one[0] - zero[0])


def default_map() -> ColumnMap:
    """The canonical names, SI units, absolute pressures, model convention."""
    return ColumnMap(specs=types.MappingProxyType(
        {key: Spec(key=key, name=key, unit=SI_UNIT[kind]) for key, kind in FIELDS.items()}))


def sidecar_path(path: pathlib.Path) -> pathlib.Path:
    """The sidecar of ``path``: the same name with ``.json`` appended, beside it (``lab.csv`` -> ``lab.csv.json``;
    a ROS 2 bag folder ``run1/`` -> ``run1.json``)."""
    path = pathlib.Path(path)
    return path.with_name(path.name + ".json")


def resolve(path: pathlib.Path, columns: Mapping[str, object] | None, topics: Mapping[str, object] | None,
            notes: list[str]) -> ColumnMap:
    """The map for the recording at ``path``: ``columns`` if given, else its sidecar if there is one, else the
    defaults; ``topics`` (role -> topic name or ``{"topic", "unit", "reference"}``) overrides the map's topics.
    What was used is appended to ``notes``."""
    side = sidecar_path(path)
    if columns is not None:
        if not isinstance(columns, Mapping):
            raise RecordingError(str(path), f"columns must be a dict in the sidecar's form, got "
                                            f"{type(columns).__name__}")
        spec: dict[str, object] = dict(columns)
        origin = "the columns argument"
        if side.is_file():
            notes.append(f"sidecar {side.name} not read: the columns argument was given")
    elif side.is_file():
        try:
            spec = json.loads(side.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as error:
            raise RecordingError(str(side), f"the sidecar cannot be read as a text file ({error})") from None
        except json.JSONDecodeError as error:
            raise RecordingError(str(side), f"the sidecar is not valid JSON ({error})") from None
        if not isinstance(spec, dict):
            raise RecordingError(str(side), "the sidecar must hold a JSON object")
        origin = f"sidecar {side.name}"
    else:
        spec = {}
        origin = "the defaults"
    if topics is not None:
        if not isinstance(topics, Mapping):
            raise RecordingError(str(path), f"topics must be a dict role -> topic, got {type(topics).__name__}")
        spec["topics"] = {**dict(spec.get("topics") or {}), **dict(topics)}  # type: ignore[arg-type]
    where = str(side) if origin.startswith("sidecar") else str(path)
    result = parse(spec, where=where, origin=origin)
    if origin != "the defaults" or topics is not None:
        notes.append(f"column and unit map from {origin}" + (" and the topics argument" if topics else ""))
    return result


def parse(spec: Mapping[str, object], *, where: str, origin: str) -> ColumnMap:
    """A ``ColumnMap`` from its JSON form; any problem is a ``RecordingError`` naming ``where`` and the key."""
    unknown = set(spec) - _KEYS
    if unknown:
        raise RecordingError(where, f"unknown keys {sorted(unknown)} in the column map (known: {sorted(_KEYS)})")
    units = _mapping(spec, "units", where)
    for kind in units:
        if kind not in _FACTORS:
            raise RecordingError(where, f"'units' has an unknown kind {kind!r} (known: {sorted(_FACTORS)})")
    reference = _choice(spec.get("pressure_reference", "absolute"), _REFERENCES, "pressure_reference", where)
    specs: dict[str, Spec] = {}
    named: set[str] = set()
    columns = _mapping(spec, "columns", where)
    for key in columns:
        if key not in FIELDS:
            raise RecordingError(where, f"'columns' names an unknown quantity {key!r} (known: {list(FIELDS)})")
    topic_units: dict[str, tuple[object, object]] = {}
    topics = dict(DEFAULT_TOPICS)
    named_topics: set[str] = set()
    for role, entry in _mapping(spec, "topics", where).items():
        if role not in ROLES:
            raise RecordingError(where, f"'topics' names an unknown role {role!r} (known: {list(ROLES)})")
        if isinstance(entry, str):
            topics[role] = entry
        elif isinstance(entry, Mapping) and isinstance(entry.get("topic"), str) and \
                not set(entry) - {"topic", "unit", "reference"}:
            topics[role] = str(entry["topic"])
            for key in ROLES[role]:
                topic_units[key] = (entry.get("unit"), entry.get("reference"))
        else:
            raise RecordingError(where, f"'topics'.{role} must be a topic name or {{\"topic\": ..., \"unit\": ..., "
                                        f"\"reference\": ...}}, got {entry!r}")
        named_topics.add(role)
    for key, kind in FIELDS.items():
        entry = columns.get(key, key)
        unit, ref = topic_units.get(key, (None, None))
        if isinstance(entry, str):
            name = entry
        elif isinstance(entry, Mapping) and isinstance(entry.get("name"), str) and \
                not set(entry) - {"name", "unit", "reference"}:
            name, unit, ref = str(entry["name"]), entry.get("unit", unit), entry.get("reference", ref)
        else:
            raise RecordingError(where, f"'columns'.{key} must be a column name or {{\"name\": ..., \"unit\": ..., "
                                        f"\"reference\": ...}}, got {entry!r}")
        if key in columns:
            named.add(key)
        unit = _unit(kind, unit if unit is not None else units.get(kind, SI_UNIT[kind]), key, where)
        ref_value = _choice(ref if ref is not None else reference, _REFERENCES, f"{key} reference", where)
        specs[key] = Spec(key=key, name=name, unit=unit, reference=ref_value if kind == "pressure" else "absolute")
    names = [s.name for s in specs.values()]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise RecordingError(where, f"the column map gives the same column {duplicated[0]!r} to several quantities")
    joint_names = spec.get("joint_names", ["hip", "knee"])
    if not (isinstance(joint_names, list) and len(joint_names) == 2 and all(isinstance(n, str) for n in joint_names)
            and joint_names[0] != joint_names[1]):
        raise RecordingError(where, f"'joint_names' must be two different names [hip, knee], got {joint_names!r}")
    delimiter = spec.get("delimiter")
    if delimiter is not None and not (isinstance(delimiter, str) and len(delimiter) == 1):
        raise RecordingError(where, f"'delimiter' must be one character, got {delimiter!r}")
    metadata = _mapping(spec, "metadata", where)
    try:
        return ColumnMap(
            specs=types.MappingProxyType(specs), named=frozenset(named),
            atmosphere=_number(spec.get("atmospheric_pressure_Pa", ATMOSPHERE), "atmospheric_pressure_Pa", where),
            command_full_scale=_number(spec.get("command_full_scale_V", 10.0), "command_full_scale_V", where),
            angle_convention=_choice(spec.get("angle_convention", "model"), ("model", "paper"), "angle_convention",
                                     where),
            delimiter=delimiter, topics=types.MappingProxyType(topics), named_topics=frozenset(named_topics),
            joint_names=(joint_names[0], joint_names[1]), metadata=types.MappingProxyType(dict(metadata)),
            origin=origin)
    except ValueError as error:
        raise RecordingError(where, str(error)) from None


def _mapping(spec: Mapping[str, object], key: str, where: str) -> Mapping[str, object]:
    value = spec.get(key, {})
    if not isinstance(value, Mapping):
        raise RecordingError(where, f"{key!r} must be a JSON object, got {value!r}")
    return value


def _choice(value: object, choices: tuple[str, ...], key: str, where: str) -> str:
    if value not in choices:
        raise RecordingError(where, f"{key!r} must be one of {list(choices)}, got {value!r}")
    return str(value)


def _number(value: object, key: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RecordingError(where, f"{key!r} must be a finite number, got {value!r}")
    return float(value)


def _unit(kind: str, unit: object, key: str, where: str) -> str:
    name = _ALIASES.get(unit, unit) if isinstance(unit, str) else unit
    if name not in _FACTORS[kind]:
        raise RecordingError(where, f"unknown {kind} unit {unit!r} for {key} (known: {list(_FACTORS[kind])})")
    return str(name)
