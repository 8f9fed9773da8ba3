"""Effects as frozen parameter records: what each parameter means, its bounds and null value, and the vector map.

An effect is a frozen dataclass whose fields are its parameters. Each field is described by a ``Parameter``
(unit, bounds, typical scale, the null value at which the effect vanishes, and its shape: one number, one per joint
``(hip, knee)``, or one per chamber ``[joint][A, B]``). An effect changes the model in up to four places, all
host-side and applied once per row when the engine is built, so that N rows can carry N different parameter sets
through one compiled step:

- ``apply(params)``: the nominal ``HydraulicParams`` it modifies (friction levels, overlaps, spool bandwidth ...);
- ``pack(row)``: its own kernel columns (``engine.layout``'s effect columns: leaks to tank, entrained air, LuGre);
- ``payload()``: a mass it adds at the foot, kg;
- ``sense(trajectory)``: a sensor model acting on a recorded ``Trajectory`` (delay, offset), never inside the step.

A fitter lists an effect's free parameters as ``Key``s, gets their bounds and scales, and maps a vector to a record
(``with_vector``) and back (``vector``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, ClassVar, Iterator, Sequence

import numpy as np

if TYPE_CHECKING:
    from hyq_mj.engine.trajectory import Trajectory
    from hyq_mj.hydraulics.params import HydraulicParams

SHAPES = {"shared": (), "joint": (2,), "chamber": (2, 2)}
JOINTS = ("hip", "knee")
CHAMBERS = ("A", "B")


class EffectError(ValueError):
    """A bad effect parameter: the message names the effect, the parameter, the value and the bound."""


@dataclasses.dataclass(frozen=True)
class Parameter:
    """What one field of an effect means.

    Attributes:
      unit: SI unit, or ``"1"`` for a ratio.
      lower, upper: physical bounds, inclusive.
      scale: a typical magnitude of a change, for a fitter's step and scaling.
      null: the value at which the effect vanishes.
      shape: ``"shared"`` (one number), ``"joint"`` ((hip, knee)) or ``"chamber"`` ([joint][A, B]).
      fit: whether a fitter varies it by default (a polytropic index, say, is held).
      doc: one line.
    """

    unit: str
    lower: float
    upper: float
    scale: float
    null: float
    shape: str = "joint"
    fit: bool = True
    doc: str = ""


@dataclasses.dataclass(frozen=True)
class Key:
    """One scalar of an effect: ``effect`` name, ``parameter`` name and ``index`` (() , (joint,) or (joint, AB))."""

    effect: str
    parameter: str
    index: tuple[int, ...] = ()

    def __str__(self) -> str:
        where = ""
        if len(self.index) >= 1:
            where = JOINTS[self.index[0]]
        if len(self.index) == 2:
            where += f" {CHAMBERS[self.index[1]]}"
        return f"{self.effect}.{self.parameter}" + (f"[{where}]" if where else "")


@dataclasses.dataclass(frozen=True)
class Effect:
    """Base of the effect records; subclasses are frozen dataclasses with ``NAME`` and ``PARAMETERS``."""

    NAME: ClassVar[str] = ""
    PARAMETERS: ClassVar[dict[str, Parameter]] = {}

    def __post_init__(self) -> None:
        for name, spec in self.PARAMETERS.items():
            object.__setattr__(self, name, _checked(self, name, spec, getattr(self, name)))

    # ------------------------------------------------------------------------------------------ the records
    @classmethod
    def null(cls) -> "Effect":
        """The record at which the effect vanishes."""
        return cls(**{name: _filled(spec.shape, spec.null) for name, spec in cls.PARAMETERS.items()})

    @property
    def is_null(self) -> bool:
        """Whether every parameter is at its null value."""
        return all(np.all(np.asarray(getattr(self, n)) == s.null) for n, s in self.PARAMETERS.items())

    @classmethod
    def keys(cls, *, joints: Sequence[int] = (0, 1), all_parameters: bool = False) -> list[Key]:
        """The free parameters for a fitter: every ``fit`` parameter (or all), on ``joints`` where per joint."""
        out = []
        for name, spec in cls.PARAMETERS.items():
            if not (spec.fit or all_parameters):
                continue
            for index in _indices(spec.shape, joints):
                out.append(Key(cls.NAME, name, index))
        return out

    @classmethod
    def bounds(cls, keys: Sequence[Key]) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper), each (len(keys),), in the parameters' units."""
        specs = [cls._spec(k) for k in keys]
        return np.array([s.lower for s in specs]), np.array([s.upper for s in specs])

    @classmethod
    def scales(cls, keys: Sequence[Key]) -> np.ndarray:
        """(len(keys),) typical magnitudes."""
        return np.array([cls._spec(k).scale for k in keys])

    def vector(self, keys: Sequence[Key]) -> np.ndarray:
        """(len(keys),) the values of ``keys`` in this record."""
        for key in keys:
            self._spec(key)
        return np.array([float(np.asarray(getattr(self, k.parameter))[k.index]) for k in keys])

    def with_vector(self, keys: Sequence[Key], values: Sequence[float]) -> "Effect":
        """A copy with ``keys`` set to ``values`` (validated against the bounds)."""
        if len(values) != len(keys):
            raise EffectError(f"{self.NAME}: {len(values)} values for {len(keys)} parameters")
        fields = {n: np.array(getattr(self, n), dtype=float) for n in self.PARAMETERS}
        for key, value in zip(keys, values):
            self._spec(key)
            fields[key.parameter][key.index] = value
        return dataclasses.replace(self, **{n: _plain(v) for n, v in fields.items()})

    @classmethod
    def _spec(cls, key: Key) -> Parameter:
        if key.effect != cls.NAME or key.parameter not in cls.PARAMETERS:
            raise EffectError(f"{cls.NAME}: no parameter {key} (has {', '.join(cls.PARAMETERS)})")
        return cls.PARAMETERS[key.parameter]

    def as_dict(self) -> dict:
        """``{"name": NAME, "parameters": {name: value (lists per joint)}}``, JSON-ready."""
        return {"name": self.NAME, "parameters": {n: _plain(np.asarray(getattr(self, n))) for n in self.PARAMETERS}}

    # ------------------------------------------------------------------------------------------ what it does
    def apply(self, params: "HydraulicParams") -> "HydraulicParams":
        """The nominal parameters as this effect changes them (default: unchanged)."""
        return params

    def pack(self, row: np.ndarray) -> None:
        """Write this effect's kernel columns into the packed row (PARAM_SIZE,) (default: none)."""

    def payload(self) -> float:
        """Mass added at the foot, kg (default 0)."""
        return 0.0

    def sense(self, trajectory: "Trajectory") -> "Trajectory":
        """The trajectory as the sensors report it (default: unchanged)."""
        return trajectory

    @property
    def senses(self) -> bool:
        """Whether this effect is a sensor model (acts in ``sense`` only)."""
        return type(self).sense is not Effect.sense


def _filled(shape: str, value: float) -> object:
    dims = SHAPES[shape]
    return value if not dims else _plain(np.full(dims, value))


def _plain(array: np.ndarray) -> object:
    """A float for a 0-d array, nested tuples of floats otherwise (hashable, comparable)."""
    array = np.asarray(array, dtype=float)
    if array.ndim == 0:
        return float(array)
    return tuple(_plain(a) for a in array)


def _indices(shape: str, joints: Sequence[int]) -> Iterator[tuple[int, ...]]:
    if shape == "shared":
        yield ()
    for j in joints if shape != "shared" else ():
        if shape == "joint":
            yield (j,)
        else:
            yield (j, 0)
            yield (j, 1)


def _checked(effect: Effect, name: str, spec: Parameter, value: object) -> object:
    """``value`` validated against ``spec``: shape, finiteness, bounds; one number fills a per-joint shape."""
    where = f"{effect.NAME}.{name}"
    dims = SHAPES[spec.shape]
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise EffectError(f"{where} must be numbers in {spec.unit}, got {value!r}") from None
    if isinstance(value, bool) or array.dtype == bool:
        raise EffectError(f"{where} must be numbers in {spec.unit}, got {value!r}")
    if array.shape != dims:
        if array.ndim == 0 and dims:
            array = np.full(dims, float(array))
        else:
            form = {"shared": "one number", "joint": "one number or (hip, knee)",
                    "chamber": "one number or [[hip A, hip B], [knee A, knee B]]"}[spec.shape]
            raise EffectError(f"{where} must be {form} in {spec.unit}, got shape {array.shape}: {value!r}")
    if not np.all(np.isfinite(array)):
        raise EffectError(f"{where} must be finite, got {value!r}")
    low, high = np.min(array), np.max(array)
    if low < spec.lower or high > spec.upper:
        bad = low if low < spec.lower else high
        hint = ""
        if bad != 0 and spec.scale > 0 and abs(math.log10(abs(bad) / spec.scale)) > 3:
            hint = f" (typical magnitude {spec.scale:g} {spec.unit}: check the unit)"
        raise EffectError(f"{where} = {bad:g} {spec.unit} is outside its bounds [{spec.lower:g}, {spec.upper:g}]"
                          f"{hint}")
    return _plain(array)
