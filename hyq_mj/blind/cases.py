"""The blind benchmark's cases: a hidden truth per case, drawn from a seed.

A case hides one effect, two, none, or one the library lacks (a play in the valve: hysteresis; a valve dead time
was the first choice, but seen from the recorded commands and readings it is a sensor delay), at a random magnitude from barely
detectable to large (log-uniform over the ranges below), under one lab excitation, at the finer step and, where
the physics allows, in another functional form than the candidate's: LuGre friction with changed levels behind
``friction``, a turbulent leak behind ``external_leakage``, air that dissolves above a saturation pressure behind
``entrained_air``. The ``none`` cases carry the finer step and a stiff LuGre bristle (a friction shape slightly
other than the static law's)."""

from __future__ import annotations

import dataclasses

import numpy as np

from hyq_mj.blind.synth import CONTROLLERS, EXCITATIONS, Synthesis
from hyq_mj.engine import effects as fx
from hyq_mj.engine.effects.base import Effect

KINDS = ("one", "two", "none", "outside")
WEIGHTS = (0.6, 0.15, 0.15, 0.1)
RANGES = {  # (low, high) of the hidden magnitude, in the unit the truth's record uses
    "friction": (20.0, 200.0), "external_leakage": (5e-14, 5e-13), "internal_leakage": (5e-14, 5e-13),
    "entrained_air": (0.002, 0.02), "bulk_modulus": (0.85, 0.5), "supply_droop": (0.8, 0.3),
    "sensor_delay": (0.002, 0.01), "payload_mass": (0.3, 3.0), "spool_bandwidth": (0.8, 0.4),
    "encoder_offset": (0.005, 0.05), "valve_overlap": (0.01, 0.08),
}
STIFF_BRISTLES = 1e7  # N/m: the LuGre bristle stiffness of every case (friction's shape differs from the static law)
REFERENCE_DROP = 1e7  # Pa: the drop at which a turbulent leak matches the laminar conductance it stands for


@dataclasses.dataclass(frozen=True)
class Truth:
    """A hidden effect.

    Attributes:
      name: the candidate that should name it (or ``"valve_hysteresis"`` outside the library).
      joint: ``"hip"``/``"knee"`` or None; chamber: ``"A"``/``"B"`` or None.
      value: its magnitude in the candidate's main parameter (for a hidden shape, the value of the candidate's law
        that stands for it).
      records: the effect records that simulate it.
      same_law: whether the truth has the candidate's own law (its fitted value is comparable).
    """

    name: str
    joint: str | None
    chamber: str | None
    value: float
    records: tuple[Effect, ...]
    same_law: bool

    @property
    def label(self) -> str:
        where = " ".join(x for x in (self.joint, self.chamber) if x)
        return f"{self.name}[{where}]" if where else self.name


@dataclasses.dataclass(frozen=True)
class Case:
    """One blind case: its seed, kind, truths and the recording's synthesis."""

    seed: int
    kind: str
    truths: tuple[Truth, ...]
    synthesis: Synthesis


def _magnitude(rng: np.random.Generator, name: str) -> float:
    barely, large = RANGES[name]  # a factor below 1 (bulk modulus, pump, spool) grows as it falls
    return float(np.exp(np.log(barely) + rng.uniform() * (np.log(large) - np.log(barely))))


def truth(name: str, rng: np.random.Generator) -> Truth:
    """A hidden ``name`` at a random place and magnitude."""
    j = int(rng.integers(2))
    c = int(rng.integers(2))
    v = _magnitude(rng, name)
    joint, pair = ("hip", "knee")[j], lambda x: tuple(x if i == j else 0.0 for i in range(2))
    if name == "friction":
        return Truth(name, joint, None, v, (fx.Friction(coulomb=pair(v), static=pair(1.5 * v)),), False)
    if name == "external_leakage":
        k = [[0.0, 0.0], [0.0, 0.0]]
        k[j][c] = v * REFERENCE_DROP / np.sqrt(2.0 * REFERENCE_DROP)
        return Truth(name, joint, "AB"[c], v, (fx.TurbulentLeakage(coefficient=k),), False)
    if name == "internal_leakage":
        return Truth(name, joint, None, v, (fx.InternalLeakage(conductance=pair(v)),), True)
    if name == "entrained_air":
        return Truth(name, joint, None, v, (fx.AirRelease(fraction=pair(v)),), False)
    if name == "bulk_modulus":
        return Truth(name, None, None, v, (fx.BulkModulus(factor=v),), True)
    if name == "supply_droop":
        return Truth(name, None, None, v, (fx.SupplyDroop(pump_flow=v),), True)
    if name == "sensor_delay":
        return Truth(name, None, None, v, (fx.SensorDelay(delay=v),), True)
    if name == "payload_mass":
        return Truth(name, None, None, v, (fx.PayloadMass(mass=v),), True)
    if name == "spool_bandwidth":
        return Truth(name, joint, None, v, (fx.SpoolBandwidth(frequency=tuple(v if i == j else 1.0
                                                                               for i in range(2))),), True)
    if name == "encoder_offset":
        v *= float(rng.choice([-1.0, 1.0]))
        return Truth(name, joint, None, v, (fx.EncoderOffset(offset=pair(v)),), True)
    if name == "valve_overlap":
        return Truth(name, joint, None, v, (fx.ValveOverlap(size=pair(v)),), True)
    raise ValueError(f"no hidden form for {name!r}")


def _bristles() -> tuple[Effect, ...]:
    return (fx.LuGre(sigma0=(STIFF_BRISTLES, STIFF_BRISTLES), sigma1=(0.0, 0.0)),)


def alone(c: Case, t: Truth) -> Synthesis:
    """The synthesis of ``c`` with ``t`` the only hidden effect (its records and the bristles of every case; no
    valve play unless ``t`` is it): what ``synth.detectability`` of one truth of a two-effect case is taken on."""
    if t not in c.truths:
        raise ValueError(f"{t.label} is not a hidden effect of case {c.seed}")
    play = c.synthesis.hysteresis if t.name == "valve_hysteresis" else 0.0
    return dataclasses.replace(c.synthesis, effects=fx.merged(t.records) + _bristles(), hysteresis=play)


def case(seed: int, *, duration: float = 4.0, kinds: tuple[str, ...] = KINDS, controller: str = "paper") -> Case:
    """The case of ``seed`` (the same seed and ``kinds``, the same case), of one of ``kinds`` (drawn with the
    ``WEIGHTS`` of those kinds; a calibration run asks for ``("none",)``), recorded under the lab loop
    ``controller`` (``synth.CONTROLLERS``; the benchmark's default, the paper's, unless told)."""
    unknown = [k for k in kinds if k not in KINDS]
    if unknown or not kinds:
        raise ValueError(f"kinds must be some of {', '.join(KINDS)}, got {', '.join(kinds) or 'none'}")
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}")
    rng = np.random.default_rng(seed)
    weights = np.array([w for k, w in zip(KINDS, WEIGHTS) if k in kinds])
    kind = str(rng.choice([k for k in KINDS if k in kinds], p=weights / weights.sum()))
    names = list(RANGES)
    truths: tuple[Truth, ...] = ()
    play = 0.0
    if kind == "one":
        truths = (truth(str(rng.choice(names)), rng),)
    elif kind == "two":
        a, b = rng.choice(names, size=2, replace=False)
        truths = (truth(str(a), rng), truth(str(b), rng))
    elif kind == "outside":
        play = float(np.exp(rng.uniform(np.log(0.03), np.log(0.1))))
        truths = (Truth("valve_hysteresis", None, None, play, (), False),)
    records = fx.merged(r for t in truths for r in t.records) + _bristles()
    excitation = str(rng.choice(EXCITATIONS + ("mix",)))
    return Case(seed=seed, kind=kind, truths=truths,
                synthesis=Synthesis(excitation=excitation, duration=duration, effects=records, hysteresis=play,
                                    seed=seed, controller=controller))

