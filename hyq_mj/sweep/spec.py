"""SPEC.json: what a sweep runs, read and checked completely before any work starts.

```json
{
  "description": "cracking pressure against the controller, one walking cycle",
  "experiment": "walking", "cycles": 1,
  "scene": "fixed", "controller": "pid",
  "design": "grid",
  "parameters": {"supply.cracking_pressure": [1.0e7, 1.2e7, 1.4e7, 1.6e7], "controller": ["pid", "gain_scheduled"]},
  "fixed": {"payload_mass.mass": 0.5},
  "metric": "IAE", "time_series": false
}
```

Keys (all optional but ``parameters``):
  ``experiment``: ``"walking"`` (the paper's cycle, ``cycles`` of 2 s, metrics over the last), ``"sine"`` (±10° at
  0.5 Hz about PID 2's point, ``duration`` s, metrics over the last period or the whole run if shorter) or
  ``"recording"`` (the commands of the file ``recording``, relative to the spec's folder, replayed open loop from
  its first angles for its length or ``duration`` s; metrics on the recorded angle minus the simulated one).
  ``scene``, ``controller``: the defaults of every row (``"fixed"``, ``"pid"``; a replay has no controller).
  ``design``: ``"grid"`` (every combination, the first parameter varying slowest) or ``"random"`` (``samples``
  rows drawn with ``seed``).
  ``parameters``: name -> a list of values (a grid's values, a random design's choices) or
  ``{"low": a, "high": b, "num": n, "log": false}`` (a grid of ``num`` values from ``low`` to ``high``; drawn
  uniformly, or log-uniformly, by a random design). Names: ``hyq_mj.sweep.parameters``.
  ``fixed``: name -> one value for every row.
  ``metric``: the criterion of the summary figure (IE, IAE, ISE, RMS or max; default IAE).
  ``time_series``: also keep every row's time series (``timeseries.parquet``).
  ``chunk``, ``scheduler``, ``workers``: defaults of the command-line options of the same names.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import numbers
import pathlib
from typing import Mapping

import numpy as np

from hyq_mj.experiments.metrics import Criteria
from hyq_mj.experiments.tracking import CONTROLLERS
from hyq_mj.leg import scenes
from hyq_mj.sweep import cluster
from hyq_mj.sweep.errors import SweepError
from hyq_mj.sweep.parameters import Target, check_value, parse, settings

EXPERIMENTS = ("walking", "sine", "recording")
DESIGNS = ("grid", "random")
METRICS = tuple(f.name for f in dataclasses.fields(Criteria))
KEYS = ("description", "experiment", "cycles", "duration", "recording", "scene", "controller", "design", "samples",
        "seed", "parameters", "fixed", "metric", "time_series", "chunk", "scheduler", "workers")
MAX_CYCLES = 100
MAX_DURATION = 600.0  # s
MAX_ROWS = 1_000_000


@dataclasses.dataclass(frozen=True)
class Experiment:
    """The experiment every row runs.

    Attributes:
      kind: ``"walking"``, ``"sine"`` or ``"recording"``.
      cycles: walking cycles (walking only).
      duration: s (sine; a recording's length to replay, None for all of it).
      recording: the recording's absolute path (recording only).
      digest: sha256 of the recording file ("" otherwise): a changed file is a different sweep.
    """

    kind: str
    cycles: int = 1
    duration: float | None = None
    recording: str | None = None
    digest: str = ""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Swept:
    """One swept parameter: ``values`` (a list), or a range ``low``...``high`` (``num`` values in a grid)."""

    target: Target
    values: tuple[object, ...] = ()
    low: float = math.nan
    high: float = math.nan
    num: int = 0
    log: bool = False

    def grid(self) -> tuple[object, ...]:
        """The values of a grid design."""
        if self.values:
            return self.values
        space = np.geomspace if self.log else np.linspace
        return tuple(float(v) for v in space(self.low, self.high, self.num))

    def draw(self, rng: np.random.Generator) -> object:
        """One value of a random design."""
        if self.values:
            return self.values[int(rng.integers(len(self.values)))]
        if self.log:
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(rng.uniform(self.low, self.high))


@dataclasses.dataclass(frozen=True)
class Spec:
    """A sweep as read from SPEC.json (see the module's docstring).

    Attributes:
      source: the file it was read from.
      document: the JSON object as read, canonical text (sorted keys).
      experiment: the experiment of every row.
      design: ``"grid"`` or ``"random"``; ``samples`` and ``seed`` for the latter.
      parameters: the swept parameters, in the file's order.
      fixed: (target, value) for every row.
      controller, scene: the rows' defaults.
      metric: the summary figure's criterion.
      time_series: whether every row's time series is kept.
      chunk, scheduler, workers: defaults of the command-line options.
    """

    source: str
    document: str
    experiment: Experiment
    design: str
    samples: int
    seed: int
    parameters: tuple[Swept, ...]
    fixed: tuple[tuple[Target, object], ...]
    controller: str
    scene: str
    metric: str
    time_series: bool
    chunk: int | None
    scheduler: str | None
    workers: int | None

    def rows(self) -> list[dict[Target, object]]:
        """Every row's values, fixed first, then the swept ones, in the design's order."""
        fixed = dict(self.fixed)
        if self.design == "grid":
            combos = itertools.product(*(p.grid() for p in self.parameters))
            return [{**fixed, **{p.target: v for p, v in zip(self.parameters, combo)}} for combo in combos]
        rng = np.random.default_rng(self.seed)
        return [{**fixed, **{p.target: p.draw(rng) for p in self.parameters}} for _ in range(self.samples)]

    @property
    def columns(self) -> tuple[Target, ...]:
        """The targets of the table's parameter columns: fixed, then swept."""
        return tuple(t for t, _ in self.fixed) + tuple(p.target for p in self.parameters)


def load(path: str | pathlib.Path) -> Spec:
    """Read and check SPEC.json; every problem is a one-line ``SweepError`` that starts with the file's name."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise SweepError(f"{path}: cannot read the spec ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise SweepError(f"{path}: not a text file") from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise SweepError(f"{path}: not valid JSON (line {error.lineno}, column {error.colno}: {error.msg})") from None
    try:
        return from_dict(document, source=str(path), folder=path.resolve().parent)
    except SweepError as error:
        raise SweepError(f"{path.name}: {error}") from None


def from_dict(document: object, *, source: str = "memory", folder: pathlib.Path = pathlib.Path(".")) -> Spec:
    """A ``Spec`` from SPEC.json's object; ``folder`` resolves a relative recording path."""
    if not isinstance(document, dict):
        raise SweepError(f"the spec must be a JSON object, got {type(document).__name__}")
    unknown = [k for k in document if k not in KEYS]
    if unknown:
        raise SweepError(f"unknown key {unknown[0]!r} (known: {', '.join(KEYS)})")
    d = document
    if "description" in d and not isinstance(d["description"], str):
        raise SweepError("description must be a string")
    experiment, recorded_scene = _experiment(d, folder)
    scene = _choice(d.get("scene", recorded_scene or "fixed"), "scene", scenes.SCENES)
    if experiment.kind == "recording":
        if "controller" in d:
            raise SweepError("controller: the recording experiment replays the recorded commands open loop, so there "
                             "is no controller to set")
        controller = "none"  # the table's controller column for an open-loop replay
    else:
        controller = _choice(d.get("controller", "pid"), "controller", CONTROLLERS)
    design = _choice(d.get("design", "grid"), "design", DESIGNS)
    samples = seed = 0
    if design == "random":
        samples = _whole(d.get("samples"), "samples", 1, MAX_ROWS, required="a random design needs samples")
        seed = _whole(d.get("seed", 0), "seed", 0, 2**63 - 1)
    else:
        for key in ("samples", "seed"):
            if key in d:
                raise SweepError(f"{key} belongs to a random design (design is 'grid')")
    parameters = _parameters(d.get("parameters"), design)
    fixed = _fixed(d.get("fixed", {}))
    _no_overlap([t for t, _ in fixed] + [p.target for p in parameters])
    if experiment.kind == "recording":
        for target in [t for t, _ in fixed] + [p.target for p in parameters]:
            if target.kind in ("controller", "gains"):
                raise SweepError(f"{target.name}: the recording experiment replays the recorded commands open loop, "
                                 "so there is no controller to set")
    metric = _choice(d.get("metric", "IAE"), "metric", METRICS)
    time_series = d.get("time_series", False)
    if not isinstance(time_series, bool):
        raise SweepError(f"time_series must be true or false, got {time_series!r}")
    chunk = None if d.get("chunk") is None else _whole(d["chunk"], "chunk", 1, MAX_ROWS)
    workers = None if d.get("workers") is None else _whole(d["workers"], "workers", 0, 4096)
    scheduler = d.get("scheduler")
    if scheduler is not None:
        scheduler = cluster.check_address(scheduler)
    spec = Spec(source, json.dumps(document, sort_keys=True), experiment, design, samples, seed, parameters, fixed,
                controller, scene, metric, time_series, chunk, scheduler, workers)
    count = samples if design == "random" else math.prod(len(p.grid()) for p in parameters)
    if count > MAX_ROWS:
        raise SweepError(f"the design has {count} rows, more than {MAX_ROWS}")
    return spec


def _experiment(d: Mapping, folder: pathlib.Path) -> tuple[Experiment, str | None]:
    """The experiment, and the scene a recording names (None elsewhere)."""
    kind = _choice(d.get("experiment", "walking"), "experiment", EXPERIMENTS)
    allowed = {"walking": ("cycles",), "sine": ("duration",), "recording": ("recording", "duration")}[kind]
    for key in ("cycles", "duration", "recording"):
        if key in d and key not in allowed:
            raise SweepError(f"{key} does not apply to the {kind} experiment (it takes {', '.join(allowed)})")
    if kind == "walking":
        return Experiment(kind, cycles=_whole(d.get("cycles", 1), "cycles", 1, MAX_CYCLES)), None
    if kind == "sine":
        return Experiment(kind, duration=_duration(d.get("duration", 4.0))), None
    if not isinstance(d.get("recording"), str):
        raise SweepError("the recording experiment needs recording: the path of a recording (CSV, NPZ, bag)")
    path = (folder / d["recording"]).resolve()
    duration = None if d.get("duration") is None else _duration(d["duration"])
    from hyq_mj.recordings import load as load_recording  # the loader's readers are heavy: only when needed

    try:
        recording = load_recording(path)
    except ValueError as error:  # RecordingError
        raise SweepError(f"recording: {str(error).splitlines()[0]}") from None
    length = float(recording.time[-1] - recording.time[0])
    if duration is not None and duration > length + 1e-9:
        raise SweepError(f"duration = {duration:g} s is longer than the recording ({length:g} s)")
    digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else _folder_digest(path)
    scene = recording.metadata.scene if recording.metadata.scene in scenes.SCENES else None
    return Experiment(kind, duration=duration, recording=str(path), digest=digest), scene


def _folder_digest(path: pathlib.Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in path.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(path)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _parameters(value: object, design: str) -> tuple[Swept, ...]:
    if not isinstance(value, dict) or not value:
        raise SweepError("parameters must be an object of at least one name -> values (a list or "
                         "{low, high, num, log})")
    out = []
    for name, values in value.items():
        target = _target(name, "parameters")
        where = f"parameters[{name!r}]"
        if isinstance(values, list):
            if not values:
                raise SweepError(f"{where} is an empty list")
            checked = tuple(_value(target, v, f"{where}[{k}]") for k, v in enumerate(values))
            if len(set(checked)) != len(checked):
                raise SweepError(f"{where} lists a value twice")
            out.append(Swept(target, checked))
        elif isinstance(values, dict):
            out.append(_range(target, values, where, design))
        else:
            raise SweepError(f"{where} must be a list of values or {{low, high, num, log}}, got {values!r}")
    return tuple(out)


def _range(target: Target, values: dict, where: str, design: str) -> Swept:
    if not target.numeric:
        raise SweepError(f"{where}: {target.name} takes a list of names, not a range")
    keys = ("low", "high", "num", "log") if design == "grid" else ("low", "high", "log")
    unknown = [k for k in values if k not in keys]
    if unknown:
        raise SweepError(f"{where}: unknown key {unknown[0]!r} (a {design} range takes {', '.join(keys)})")
    for key in ("low", "high"):
        if key not in values:
            raise SweepError(f"{where} needs {key}")
    low = _value(target, values["low"], f"{where}.low")
    high = _value(target, values["high"], f"{where}.high")
    if not low < high:
        raise SweepError(f"{where}: low ({low:g}) must be below high ({high:g})")
    log = values.get("log", False)
    if not isinstance(log, bool):
        raise SweepError(f"{where}.log must be true or false, got {log!r}")
    if log and low <= 0:
        raise SweepError(f"{where}: a log range needs low > 0, got {low:g}")
    num = 0
    if design == "grid":
        num = _whole(values.get("num"), f"{where}.num", 2, MAX_ROWS, required=f"{where}: a grid range needs num")
    return Swept(target, low=float(low), high=float(high), num=num, log=log)


def _fixed(value: object) -> tuple[tuple[Target, object], ...]:
    if not isinstance(value, dict):
        raise SweepError(f"fixed must be an object of name -> value, got {value!r}")
    return tuple((t, _value(t, v, f"fixed[{n!r}]")) for n, v in value.items() for t in [_target(n, "fixed")])


def _target(name: str, where: str) -> Target:
    try:
        return parse(name)
    except SweepError as error:
        raise SweepError(f"{where}: {error}") from None


def _value(target: Target, value: object, where: str) -> object:
    """``value`` checked alone: its type, and the bounds of the record or effect it sets (the other parameters at
    their defaults; combinations are checked row by row later)."""
    try:
        checked = check_value(target, value)
        settings({target: checked}, controller="pid", scene="fixed")
    except SweepError as error:
        raise SweepError(f"{where} = {value!r}: {error}") from None
    return checked


def _no_overlap(targets: list[Target]) -> None:
    seen: dict[tuple, str] = {}
    for target in targets:
        if target.kind in ("controller", "scene"):
            atoms = [(target.kind,)]
        elif target.kind == "effect":
            atoms = [(k.effect, k.parameter, k.index) for k in target.keys]
        else:
            atoms = [(target.kind, target.record, target.field, j) for j in (target.joints or (None,))]
        for atom in atoms:
            if atom in seen:
                raise SweepError(f"{target.name} and {seen[atom]} set the same quantity: give it once")
            seen[atom] = target.name


def _choice(value: object, name: str, options: tuple[str, ...]) -> str:
    if value not in options:
        raise SweepError(f"{name} must be one of {', '.join(options)}, got {value!r}")
    return str(value)


def _whole(value: object, name: str, low: int, high: int, *, required: str = "") -> int:
    if value is None and required:
        raise SweepError(required)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not low <= value <= high:
        raise SweepError(f"{name} must be a whole number in [{low}, {high}], got {value!r}")
    return int(value)


def _duration(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 < value <= MAX_DURATION:
        raise SweepError(f"duration must be a number of seconds in (0, {MAX_DURATION:g}], got {value!r}")
    if abs(value * 1000 - round(value * 1000)) > 1e-6:
        raise SweepError(f"duration must be a whole number of 1 ms steps, got {value!r} s")
    return float(value)
