"""``Recording``: a recording of the leg in SI units and the model's convention, and its ``Metadata``."""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping

import numpy as np

from hyq_mj.recordings.errors import RecordingError

JOINTS = ("hip", "knee")
CHAMBERS = ("A", "B")
SCENES = ("fixed", "slider")


def freeze(value: object) -> object:
    """A read-only deep copy of a JSON-like value: dicts -> MappingProxyType, lists -> tuples."""
    if isinstance(value, Mapping):
        return types.MappingProxyType({str(k): freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(freeze(v) for v in value)
    return value


def thaw(value: object) -> object:
    """The inverse of ``freeze``: plain dicts and lists (for JSON)."""
    if isinstance(value, Mapping):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [thaw(v) for v in value]
    return value


@dataclasses.dataclass(frozen=True)
class Metadata:
    """What is known about a recording besides its samples.

    Attributes:
      source: the file (or bag folder) it was read from, or a description for one made in memory.
      format: ``"csv"``, ``"npz"``, ``"rosbag1"``, ``"rosbag2-sqlite3"``, ``"rosbag2-mcap"`` or ``"memory"``.
      scene: ``"fixed"`` or ``"slider"`` if known, else None.
      controller: the controller that ran (free text, e.g. ``"pid"``), if known.
      gains: the controller's gains as the file or sidecar gave them (read-only JSON-like mapping), if known.
      sensors: notes on the sensors (free text), e.g. the pressure sensors' type.
      notes: what the loader did, in order: the map used, units converted, samples filled, resampling.
      extras: columns the file had besides the canonical ones (e.g. ``workspace_hip``), (T,) arrays, read-only;
        after resampling, held at the nearest earlier sample.
      resampled_from_hz: the median sampling rate of the file, Hz, if the loader resampled it to 1 kHz, else None.
    """

    source: str = "memory"
    format: str = "memory"
    scene: str | None = None
    controller: str | None = None
    gains: Mapping[str, object] | None = None
    sensors: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    extras: Mapping[str, np.ndarray] = dataclasses.field(default_factory=lambda: types.MappingProxyType({}))
    resampled_from_hz: float | None = None

    def __post_init__(self) -> None:
        if self.scene is not None and self.scene not in SCENES:
            raise RecordingError(self.source, f"metadata scene must be one of {list(SCENES)} or unknown, got "
                                              f"{self.scene!r}")
        if self.controller is not None and not isinstance(self.controller, str):
            raise RecordingError(self.source, f"metadata controller must be text, got {self.controller!r}")
        if self.gains is not None:
            if not isinstance(self.gains, Mapping):
                raise RecordingError(self.source, f"metadata gains must be a JSON object, got {self.gains!r}")
            object.__setattr__(self, "gains", freeze(self.gains))
        object.__setattr__(self, "sensors", tuple(str(s) for s in self.sensors))
        object.__setattr__(self, "notes", tuple(str(n) for n in self.notes))
        extras = {}
        for name, values in self.extras.items():
            array = np.array(values, dtype=float)
            array.flags.writeable = False
            extras[str(name)] = array
        object.__setattr__(self, "extras", types.MappingProxyType(extras))


@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """A recording of the leg: T samples, SI units, model convention (``hyq_mj.leg.conventions``), absolute pressures.

    Attributes:
      time: (T,) s, strictly increasing.
      u: (T, 2) valve commands [hip, knee], normalised (1 = +10 V); sample k is the command applied during the step
        that ends at ``time[k]`` (as ``python -m hyq_mj.run`` writes them).
      q: (T, 2) joint angles [hip, knee], rad.
      pressures: (T, 2, 2) chamber pressures [joint, A/B], Pa absolute, or None if not measured.
      supply_pressure: (T,) Pa absolute, or None.
      reference: (T, 2) joint references [hip, knee], rad, or None.
      slider_height: (T,) height of the slider, m, or None.
      metadata: ``Metadata``.

    Arrays are copied as float64 and read-only; every value must be finite and ``u`` within [-1.05, 1.05] (the
    loaders report values outside that against the file's rows before they get here).
    """

    time: np.ndarray
    u: np.ndarray
    q: np.ndarray
    pressures: np.ndarray | None = None
    supply_pressure: np.ndarray | None = None
    reference: np.ndarray | None = None
    slider_height: np.ndarray | None = None
    metadata: Metadata = dataclasses.field(default_factory=Metadata)

    def __post_init__(self) -> None:
        source = self.metadata.source if isinstance(self.metadata, Metadata) else "memory"
        if not isinstance(self.metadata, Metadata):
            raise RecordingError(source, f"Recording.metadata must be a Metadata, got {type(self.metadata).__name__}")
        time = self._array("time", self.time, source, ())
        n = time.shape[0]
        if n < 2:
            raise RecordingError(source, f"Recording.time needs at least 2 samples, got {n}")
        step = np.diff(time)
        if not np.all(step > 0):
            row = int(np.argmax(step <= 0)) + 1
            raise RecordingError(source, f"Recording.time must increase: sample {row} ({time[row]:.6g} s) follows "
                                         f"{time[row - 1]:.6g} s")
        self._array("u", self.u, source, (2,), n)
        self._array("q", self.q, source, (2,), n)
        if np.any(np.abs(self.u) > 1.05):
            raise RecordingError(source, "Recording.u must lie within [-1, 1] (normalised valve commands, ±5 % "
                                         f"tolerance), got up to {np.max(np.abs(self.u)):.6g}")
        for name, tail in (("pressures", (2, 2)), ("supply_pressure", ()), ("reference", (2,)),
                           ("slider_height", ())):
            if getattr(self, name) is not None:
                self._array(name, getattr(self, name), source, tail, n)
        for name in ("pressures", "supply_pressure"):
            value = getattr(self, name)
            if value is not None and np.any(value < 0):
                raise RecordingError(source, f"Recording.{name} is absolute and cannot be negative, got "
                                             f"{np.min(value):.6g} Pa")

    def _array(self, name: str, value: object, source: str, tail: tuple[int, ...], n: int | None = None
               ) -> np.ndarray:
        try:
            array = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise RecordingError(source, f"Recording.{name} must be an array of numbers") from None
        expected = ("T",) + tail
        if array.ndim != len(expected) or array.shape[1:] != tail or (n is not None and array.shape[0] != n):
            shape = (n if n is not None else "T",) + tail
            raise RecordingError(source, f"Recording.{name} must have shape {shape}, got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise RecordingError(source, f"Recording.{name} must be finite, got {int(np.sum(~np.isfinite(array)))} "
                                         "NaN or infinite values")
        array.flags.writeable = False
        object.__setattr__(self, name, array)
        return array

    def __len__(self) -> int:
        return int(self.time.shape[0])

    @property
    def duration(self) -> float:
        """Last time minus first time, s."""
        return float(self.time[-1] - self.time[0])

    @property
    def rate(self) -> float:
        """The median sampling rate, Hz (1000 after loading: the loaders resample to 1 kHz)."""
        return float(1.0 / np.median(np.diff(self.time)))

    def channels(self) -> dict[str, np.ndarray]:
        """The measured channels by name, each (T,) in SI units: ``q_hip``, ``q_knee`` (rad), then where measured
        ``p_hip_A`` ... ``p_knee_B`` and ``p_supply`` (Pa absolute), ``slider_height`` (m)."""
        out = {f"q_{joint}": self.q[:, j] for j, joint in enumerate(JOINTS)}
        if self.pressures is not None:
            for j, joint in enumerate(JOINTS):
                for c, chamber in enumerate(CHAMBERS):
                    out[f"p_{joint}_{chamber}"] = self.pressures[:, j, c]
        if self.supply_pressure is not None:
            out["p_supply"] = self.supply_pressure
        if self.slider_height is not None:
            out["slider_height"] = self.slider_height
        return out

    def differences(self, other: Recording, *, rtol: float = 0.0, atol: float = 0.0) -> tuple[str, ...]:
        """The data fields (time, u, q, pressures, supply_pressure, reference, slider_height) in which ``other``
        differs from this one beyond ``atol + rtol·|value|``; empty if none. Metadata is not compared."""
        out = []
        for name in ("time", "u", "q", "pressures", "supply_pressure", "reference", "slider_height"):
            a, b = getattr(self, name), getattr(other, name)
            if a is None or b is None:
                if (a is None) != (b is None):
                    out.append(name)
            elif a.shape != b.shape or not np.allclose(a, b, rtol=rtol, atol=atol):
                out.append(name)
        return tuple(out)

    def equal_data(self, other: Recording, *, rtol: float = 0.0, atol: float = 0.0) -> bool:
        """True if every data field equals ``other``'s (exactly by default); metadata is not compared."""
        return not self.differences(other, rtol=rtol, atol=atol)

    def __eq__(self, other: object) -> bool:
        """Exactly equal data and equal metadata apart from ``source``, ``format`` and the loader's ``notes``."""
        if not isinstance(other, Recording):
            return NotImplemented
        if not self.equal_data(other):
            return False
        fields = [f.name for f in dataclasses.fields(Metadata) if f.name not in ("source", "format", "notes", "extras")]
        if any(getattr(self.metadata, f) != getattr(other.metadata, f) for f in fields):
            return False
        a, b = self.metadata.extras, other.metadata.extras
        return set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)

    __hash__ = None  # type: ignore[assignment]
