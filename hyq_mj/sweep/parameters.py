"""The names a sweep varies, and how a row's values become the records the engine and the controllers run.

A name is one of:

- ``controller`` (``"pid"`` or ``"gain_scheduled"``) and ``scene`` (``"fixed"`` or ``"slider"``);
- ``gains.scale``, ``gains.scale[hip]``, ``gains.scale[knee]``: a factor on the controller's gains (all three of
  Table 2's rows under gain scheduling), 0...10;
- a ``HydraulicParams`` field by dotted path, the nominal leg the controller knows: ``fluid.<field>``,
  ``supply.<field>``, and per joint ``valve.<field>``, ``cylinder.<field>`` (both joints, or ``[hip]``/``[knee]``);
  the nominal seal friction is ``params.friction.<field>[hip|knee]`` (``params.`` may prefix any of them);
- an effect parameter, ``<effect>.<parameter>`` with ``[hip]``/``[knee]`` (and ``[hip A]`` ... for per-chamber
  ones) where it is per joint, e.g. ``friction.coulomb[knee]`` (a change of the nominal friction, N) or
  ``payload_mass.mass``: the leg's deviations from the nominal, which the controller does not know.

Numbers are SI units, as the records take them.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
from typing import Mapping

from hyq_mj.engine.effects import EFFECTS, Effect, Key
from hyq_mj.experiments.tracking import CONTROLLERS
from hyq_mj.hydraulics.cylinder import CylinderParams
from hyq_mj.hydraulics.fluid import FluidParams
from hyq_mj.hydraulics.friction import FrictionParams
from hyq_mj.hydraulics.params import HydraulicParams
from hyq_mj.hydraulics.supply import SupplyParams
from hyq_mj.hydraulics.valve import ValveParams
from hyq_mj.leg import scenes
from hyq_mj.sweep.errors import SweepError

RECORDS: dict[str, type] = {"fluid": FluidParams, "supply": SupplyParams, "valve": ValveParams,
                            "cylinder": CylinderParams, "friction": FrictionParams}
PER_JOINT = ("valve", "cylinder", "friction")
JOINTS = scenes.JOINTS
GAIN_SCALE_LIMIT = 10.0  # the largest factor on the paper's gains accepted
_NAME = re.compile(r"^([A-Za-z_][A-Za-z0-9_.]*?)(?:\[([^\]]*)\])?$")


@dataclasses.dataclass(frozen=True)
class Target:
    """What one name sets.

    Attributes:
      name: the canonical name (the table's column).
      kind: ``"controller"``, ``"scene"``, ``"gains"``, ``"hydraulic"`` or ``"effect"``.
      record: the ``HydraulicParams`` part (``fluid`` ... ``friction``) or the effect's name; ``""`` otherwise.
      field: the record's field or the effect's parameter; ``""`` otherwise.
      joints: the joints it sets (0 hip, 1 knee); () for a shared quantity.
      keys: for an effect, the ``Key``s it sets (one per scalar).
      unit: the unit of its numbers, where known (``""`` for the names that take words).
    """

    name: str
    kind: str
    record: str = ""
    field: str = ""
    joints: tuple[int, ...] = ()
    keys: tuple[Key, ...] = ()
    unit: str = ""

    @property
    def numeric(self) -> bool:
        """Whether it takes numbers (else words: a controller or a scene)."""
        return self.kind not in ("controller", "scene")


def known() -> str:
    """The families of names, for an error message."""
    return ("controller, scene, gains.scale[hip|knee], fluid.<field>, supply.<field>, valve.<field>[hip|knee], "
            "cylinder.<field>[hip|knee], params.friction.<field>[hip|knee], and <effect>.<parameter>[...] for the "
            f"effects {', '.join(EFFECTS)}")


def parse(name: object) -> Target:
    """The ``Target`` of ``name``; an unknown name, field or index is a ``SweepError``."""
    if not isinstance(name, str):
        raise SweepError(f"a parameter name must be a string, got {name!r}")
    text = re.sub(r"\s+", " ", name.strip())
    match = _NAME.match(text.replace("[ ", "[").replace(" ]", "]"))
    if match is None:
        raise SweepError(f"unknown parameter {name!r} (known: {known()})")
    path, index = match.group(1), match.group(2)
    if path in ("controller", "scene"):
        if index is not None:
            raise SweepError(f"{path} takes no [index], got {name!r}")
        return Target(path, path)
    if path == "gains.scale":
        joints = _joints(index, name)
        return Target(_canonical(path, index), "gains", joints=joints, unit="1")
    parts = path.split(".")
    if parts[0] == "params" and len(parts) == 3 and parts[1] in RECORDS:
        return _hydraulic(parts[1], parts[2], index, name)
    if len(parts) == 2 and parts[0] in RECORDS and parts[0] != "friction":
        return _hydraulic(parts[0], parts[1], index, name)
    if len(parts) == 2 and parts[0] in EFFECTS:
        return _effect(parts[0], parts[1], index, name)
    raise SweepError(f"unknown parameter {name!r} (known: {known()})")


def _canonical(path: str, index: str | None) -> str:
    return path if index is None else f"{path}[{index}]"


def _joints(index: str | None, name: str) -> tuple[int, ...]:
    if index is None:
        return (0, 1)
    if index not in JOINTS:
        raise SweepError(f"{name!r}: the index must be [hip] or [knee], got [{index}]")
    return (JOINTS.index(index),)


def _hydraulic(record: str, field: str, index: str | None, name: str) -> Target:
    cls = RECORDS[record]
    fields = [f.name for f in dataclasses.fields(cls)]
    if field not in fields:
        raise SweepError(f"unknown parameter {name!r}: {cls.__name__} has no field {field!r} "
                         f"(fields: {', '.join(fields)})")
    prefix = "params.friction" if record == "friction" else record
    if record not in PER_JOINT:
        if index is not None:
            raise SweepError(f"{name!r}: {record} is shared by both joints and takes no [index]")
        return Target(f"{prefix}.{field}", "hydraulic", record, field)
    return Target(_canonical(f"{prefix}.{field}", index), "hydraulic", record, field, _joints(index, name))


def _effect(effect: str, parameter: str, index: str | None, name: str) -> Target:
    cls = EFFECTS[effect]
    if parameter not in cls.PARAMETERS:
        raise SweepError(f"unknown parameter {name!r}: the effect {effect} has no parameter {parameter!r} "
                         f"(parameters: {', '.join(cls.PARAMETERS)})")
    spec = cls.PARAMETERS[parameter]
    shape = spec.shape
    if shape == "shared":
        if index is not None:
            raise SweepError(f"{name!r}: {effect}.{parameter} is one number and takes no [index]")
        indices: list[tuple[int, ...]] = [()]
    elif shape == "joint":
        indices = [(j,) for j in _joints(index, name)]
    else:
        words = (index or "").split(" ")
        if index is None:
            indices = [(j, c) for j in (0, 1) for c in (0, 1)]
        elif len(words) == 1 and words[0] in JOINTS:
            indices = [(JOINTS.index(words[0]), c) for c in (0, 1)]
        elif len(words) == 2 and words[0] in JOINTS and words[1] in ("A", "B"):
            indices = [(JOINTS.index(words[0]), "AB".index(words[1]))]
        else:
            raise SweepError(f"{name!r}: the index must be [hip], [knee], [hip A], [hip B], [knee A] or [knee B]")
    return Target(_canonical(f"{effect}.{parameter}", index), "effect", effect, parameter,
                  tuple(sorted({i[0] for i in indices if i})), tuple(Key(effect, parameter, i) for i in indices),
                  spec.unit)


def check_value(target: Target, value: object) -> object:
    """``value`` as the target takes it (a float, or a controller or scene name); else a ``SweepError``."""
    if target.kind == "controller":
        if value not in CONTROLLERS:
            raise SweepError(f"controller must be one of {', '.join(CONTROLLERS)}, got {value!r}")
        return value
    if target.kind == "scene":
        if value not in scenes.SCENES:
            raise SweepError(f"scene must be one of {', '.join(scenes.SCENES)}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        raise SweepError(f"{target.name} must be a finite number{_in(target)}, got {value!r}")
    value = float(value)
    if target.kind == "gains" and not 0.0 <= value <= GAIN_SCALE_LIMIT:
        raise SweepError(f"{target.name} = {value:g} is outside its bounds [0, {GAIN_SCALE_LIMIT:g}]")
    return value


def _in(target: Target) -> str:
    return f" in {target.unit}" if target.unit and target.unit != "1" else ""


@dataclasses.dataclass(frozen=True)
class Settings:
    """What one row runs: the nominal parameters, the effects, the controller, its gain factors and the scene.

    Attributes:
      params: the nominal ``HydraulicParams`` (what the controller's overlap compensation knows).
      effects: effect records, in ``EFFECTS`` order.
      controller: ``"pid"`` or ``"gain_scheduled"`` (``"none"`` for an open-loop replay).
      gains_scale: (hip, knee) factors on the paper's gains.
      scene: ``"fixed"`` or ``"slider"``.
    """

    params: HydraulicParams
    effects: tuple[Effect, ...]
    controller: str
    gains_scale: tuple[float, float]
    scene: str


def settings(values: Mapping[Target, object], *, controller: str, scene: str) -> Settings:
    """The ``Settings`` of one row from its values (checked by ``check_value``); ``controller`` and ``scene`` are
    the defaults a value may override. A value the records refuse is a ``SweepError`` with their message."""
    scale = [1.0, 1.0]
    shared: dict[str, dict[str, float]] = {"fluid": {}, "supply": {}}
    per_joint: dict[str, list[dict[str, float]]] = {r: [{}, {}] for r in PER_JOINT}
    effects: dict[str, list[tuple[Key, float]]] = {}
    for target, value in values.items():
        if target.kind == "controller":
            controller = str(value)
        elif target.kind == "scene":
            scene = str(value)
        elif target.kind == "gains":
            for j in target.joints:
                scale[j] = float(value)
        elif target.kind == "hydraulic" and target.record in shared:
            shared[target.record][target.field] = float(value)
        elif target.kind == "hydraulic":
            for j in target.joints:
                per_joint[target.record][j][target.field] = float(value)
        else:
            effects.setdefault(target.record, []).extend((k, float(value)) for k in target.keys)
    try:
        base = HydraulicParams()
        fluid = dataclasses.replace(base.fluid, **shared["fluid"])
        supply = dataclasses.replace(base.supply, **shared["supply"])
        pairs = {r: tuple(dataclasses.replace(getattr(base, r + "s")[j], **per_joint[r][j]) for j in (0, 1))
                 for r in PER_JOINT}
        params = HydraulicParams(fluid=fluid, supply=supply, valve=pairs["valve"], cylinder=pairs["cylinder"],
                                 friction=pairs["friction"])
        records = []
        for name, cls in EFFECTS.items():
            if name in effects:
                keys, numbers_ = zip(*effects[name])
                records.append(cls.null().with_vector(list(keys), list(numbers_)))
        applied = params
        for record in records:  # what each effect makes of the nominal, checked here rather than in a task
            applied = record.apply(applied)
    except (ValueError, TypeError) as error:
        raise SweepError(str(error).split("\n")[0]) from None
    return Settings(params, tuple(records), controller, (scale[0], scale[1]), scene)
