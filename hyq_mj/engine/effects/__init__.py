"""The effects the nominal model can be extended with, each a frozen parameter record (``base``), one file each.

``EFFECTS`` maps every name to its record class; ``from_dict``/``to_dict`` read and write a list of records as
JSON-ready data.
"""

from __future__ import annotations

import json
import pathlib
from typing import Iterable

from hyq_mj import _validate
from hyq_mj.engine.effects.base import Effect, EffectError, Key, Parameter
from hyq_mj.engine.effects.fluid import AirRelease, BulkModulus, EntrainedAir
from hyq_mj.engine.effects.friction import Friction, LuGre
from hyq_mj.engine.effects.leakage import ExternalLeakage, InternalLeakage, TurbulentLeakage
from hyq_mj.engine.effects.overlap import ValveOverlap
from hyq_mj.engine.effects.payload import PayloadMass
from hyq_mj.engine.effects.sensors import EncoderOffset, SensorDelay, SensorNoise
from hyq_mj.engine.effects.spool import SpoolBandwidth
from hyq_mj.engine.effects.supply import SupplyDroop

EFFECTS: dict[str, type[Effect]] = {cls.NAME: cls for cls in (
    Friction, ValveOverlap, InternalLeakage, ExternalLeakage, EntrainedAir, BulkModulus, SupplyDroop, SensorDelay,
    PayloadMass, SpoolBandwidth, EncoderOffset, LuGre, SensorNoise, TurbulentLeakage, AirRelease)}


def merged(records: Iterable[Effect]) -> tuple[Effect, ...]:
    """One record per effect, in the order each first appears: records of one effect are combined, their changes
    from the null value added (a payload of 0.1 kg and one of 2 kg give 2.1 kg)."""
    out: dict[str, Effect] = {}
    for r in records:
        if r.NAME in out:
            keys = type(r).keys(all_parameters=True)
            a, b, null = out[r.NAME].vector(keys), r.vector(keys), type(r).null().vector(keys)
            out[r.NAME] = out[r.NAME].with_vector(keys, a + b - null)
        else:
            out[r.NAME] = r
    return tuple(out.values())


def to_dict(effects: Iterable[Effect]) -> list[dict]:
    """JSON-ready ``[{"name", "parameters"}, ...]``."""
    return [e.as_dict() for e in effects]


def from_dict(items: list[dict]) -> tuple[Effect, ...]:
    """Records from ``to_dict``'s form; an unknown name or parameter is an ``EffectError`` naming it."""
    out = []
    if not isinstance(items, list):
        raise EffectError(f"effects must be a list of {{'name', 'parameters'}} objects, got {type(items).__name__}")
    for k, item in enumerate(items):
        if not isinstance(item, dict) or "name" not in item:
            raise EffectError(f"effects[{k}] must be an object with 'name' and 'parameters', got {item!r}")
        cls = EFFECTS.get(item["name"])
        if cls is None:
            raise EffectError(f"effects[{k}]: unknown effect {item['name']!r} (known: {', '.join(EFFECTS)})")
        parameters = item.get("parameters", {})
        unknown = set(parameters) - set(cls.PARAMETERS)
        if unknown:
            raise EffectError(f"effects[{k}] ({cls.NAME}): unknown parameters {sorted(unknown)} "
                              f"(known: {', '.join(cls.PARAMETERS)})")
        out.append(cls(**parameters))
    return tuple(out)


def save(path: str | pathlib.Path, effects: Iterable[Effect], *, extra: dict | None = None) -> None:
    """Write ``{"effects": to_dict(effects), **extra}`` as JSON to a new file ``path`` (never over an existing one)."""
    path = pathlib.Path(path)
    if path.exists():
        raise FileExistsError(f"{path} exists; nothing is overwritten")
    path.write_text(json.dumps({"effects": to_dict(effects), **(extra or {})}, indent=2) + "\n", encoding="utf-8")


def load(path: str | pathlib.Path) -> tuple[Effect, ...]:
    """The effect records of a JSON file written by ``save`` (a ``model.json`` of the diagnosis, say), for
    ``Simulator(effects=load(path))``; a missing, unreadable or malformed file is an ``EffectError`` naming it."""
    path = pathlib.Path(path)
    try:
        data = _validate.read_json(path)
    except ValueError as error:
        raise EffectError(f"{path}: {error}") from None
    if not isinstance(data, dict) or "effects" not in data:
        raise EffectError(f"{path}: expected an object with an 'effects' list")
    try:
        return from_dict(data["effects"])
    except EffectError as error:
        raise EffectError(f"{path}: {error}") from None


__all__ = [
    "EFFECTS", "AirRelease", "BulkModulus", "Effect", "EffectError", "EncoderOffset", "EntrainedAir", "ExternalLeakage",
    "Friction", "InternalLeakage", "Key", "LuGre", "Parameter", "PayloadMass", "SensorDelay", "SensorNoise",
    "SpoolBandwidth", "SupplyDroop", "TurbulentLeakage", "ValveOverlap", "from_dict", "load", "save", "to_dict",
]
