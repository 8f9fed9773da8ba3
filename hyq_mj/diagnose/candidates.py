"""The candidate effects of a diagnosis: every library effect, per joint (or chamber) where that is physical."""

from __future__ import annotations

import dataclasses
from typing import Iterable, Sequence

import numpy as np

from hyq_mj.engine.effects import EFFECTS
from hyq_mj.engine.effects.base import Effect, Key

NAMES = ("friction", "valve_overlap", "internal_leakage", "external_leakage", "entrained_air", "bulk_modulus",
         "supply_droop", "sensor_delay", "payload_mass", "spool_bandwidth", "encoder_offset")
"""The candidate effects, in the issue's order."""

JOINT_NAMES = ("hip", "knee")
CHAMBER_NAMES = ("A", "B")
PRESSURE_ONLY = ("internal_leakage", "external_leakage", "entrained_air", "bulk_modulus", "supply_droop")
"""Effects that act on the oil first: without measured pressures their signature is in the angles alone, weaker and
shared with others (a leak and an overlap both slow a joint), so they are tried but flagged as weakly identifiable."""

PARAMETERS: dict[str, tuple[str, ...]] = {
    "friction": ("coulomb", "viscous"),
    "valve_overlap": ("size",),
    "supply_droop": ("pump_flow",),
}
"""The parameters fitted per effect where not all of its ``fit`` parameters are (the rest held at null: the overlap's
asymmetry and the relief valve are second order for the lab excitations). The friction's breakaway level moves with
its sliding level (``model`` sets ``static`` to the fitted ``coulomb`` change: one dry level, the nominal gap
between the two kept, so that the breakaway force never falls below the sliding one)."""


@dataclasses.dataclass(frozen=True)
class Candidate:
    """One effect at one place: the parameters a fit varies.

    Attributes:
      name: the effect's name (``EFFECTS``).
      keys: the fitted scalars (``Key``), all of one effect.
      joints: the joints it acts on (names), empty for the whole leg.
      chamber: the chamber (``"A"``/``"B"``) for a per-chamber effect, else None.
    """

    name: str
    keys: tuple[Key, ...]
    joints: tuple[str, ...]
    chamber: str | None = None

    @property
    def label(self) -> str:
        """``friction[knee]``, ``external_leakage[knee A]``, ``bulk_modulus``."""
        where = " ".join(self.joints + ((self.chamber,) if self.chamber else ()))
        return f"{self.name}[{where}]" if where else self.name

    @property
    def lower(self) -> np.ndarray:
        return EFFECTS[self.name].bounds(self.keys)[0]

    @property
    def upper(self) -> np.ndarray:
        return EFFECTS[self.name].bounds(self.keys)[1]

    @property
    def scale(self) -> np.ndarray:
        return EFFECTS[self.name].scales(self.keys)

    @property
    def null(self) -> np.ndarray:
        cls = EFFECTS[self.name]
        return np.array([cls.PARAMETERS[k.parameter].null for k in self.keys])

    def units(self) -> tuple[str, ...]:
        cls = EFFECTS[self.name]
        return tuple(cls.PARAMETERS[k.parameter].unit for k in self.keys)

    def parameter_names(self) -> tuple[str, ...]:
        """The fitted parameters' names, ``coulomb``, ``conductance`` (one effect at one place each)."""
        return tuple(k.parameter for k in self.keys)


def _of(name: str) -> list[Candidate]:
    cls = EFFECTS[name]
    wanted = PARAMETERS.get(name)
    keys = [k for k in cls.keys() if wanted is None or k.parameter in wanted]
    shapes = {cls.PARAMETERS[k.parameter].shape for k in keys}
    if shapes == {"shared"}:
        return [Candidate(name, tuple(keys), ())]
    out = []
    for j, joint in enumerate(JOINT_NAMES):
        if shapes == {"chamber"}:
            for c, chamber in enumerate(CHAMBER_NAMES):
                mine = tuple(k for k in keys if k.index == (j, c))
                out.append(Candidate(name, mine, (joint,), chamber))
        else:
            mine = tuple(k for k in keys if k.index[:1] == (j,))
            out.append(Candidate(name, mine, (joint,)))
    return out


def candidates(names: Sequence[str] | None = None) -> tuple[Candidate, ...]:
    """The candidates of the effects ``names`` (default all of ``NAMES``); an unknown name is a ``ValueError``
    naming it and the known ones."""
    names = NAMES if names is None else tuple(names)
    unknown = [n for n in names if n not in NAMES]
    if unknown:
        raise ValueError(f"unknown candidate {unknown[0]!r} (known: {', '.join(NAMES)})")
    return tuple(c for n in dict.fromkeys(names) for c in _of(n))


def model(parts: Iterable[tuple[Candidate, np.ndarray]]) -> tuple[Effect, ...]:
    """The effect records of fitted candidates ``(candidate, values)``; two places of one effect share its record."""
    records: dict[str, Effect] = {}
    for cand, values in parts:
        record = records.get(cand.name, EFFECTS[cand.name].null())
        # a fitter's z-space round trip can leave a value one ulp outside its bound
        values = np.clip(np.asarray(values, dtype=float), cand.lower, cand.upper)
        keys, values = list(cand.keys), [float(v) for v in values]
        if cand.name == "friction":
            keys += [Key("friction", "static", k.index) for k in cand.keys if k.parameter == "coulomb"]
            values += [v for k, v in zip(cand.keys, values) if k.parameter == "coulomb"]
        records[cand.name] = record.with_vector(keys, values)
    return tuple(records.values())


def applies(effects: Sequence[Effect]) -> bool:
    """Whether the nominal parameters take the records ``effects`` (a friction change below the nominal friction,
    say, is refused by the friction law's own validation, inside the record's bounds)."""
    from hyq_mj.engine.effects.base import EffectError
    from hyq_mj.hydraulics.params import HydraulicParams

    params = HydraulicParams()
    try:
        for e in effects:
            params = e.apply(params)
    except (EffectError, ValueError):
        return False
    return True


def pairs(ranked: Sequence[Candidate]) -> list[tuple[Candidate, Candidate]]:
    """The pairs forward selection tries after ``ranked[0]``: it with each other candidate (other places of the
    same parameters excluded where they are the same scalars)."""
    first = ranked[0]
    return [(first, c) for c in ranked[1:] if not set(c.keys) & set(first.keys)]
