"""From validated streams to a ``Recording``: onto one 1 kHz time base (resampled where needed, and noted), with the
metadata the map and the file give."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from hyq_mj.recordings import resample
from hyq_mj.recordings.base import SCENES, Metadata, Recording
from hyq_mj.recordings.columns import ColumnMap
from hyq_mj.recordings.errors import RecordingError
from hyq_mj.recordings.table import Stream
from hyq_mj.recordings.validate import check, limits_for

_METADATA_KEYS = ("scene", "controller", "gains", "sensors")


def recording(file: str, fmt: str, streams: Sequence[Stream], colmap: ColumnMap, notes: list[str], *,
              embedded: Mapping[str, object] | None = None) -> Recording:
    """Validate ``streams``, put them on one time base and build the ``Recording``.

    ``embedded`` is metadata the file itself carries (an NPZ's ``metadata``); the map's ``metadata`` overrides it.
    """
    meta = _metadata(file, {**dict(embedded or {}), **dict(colmap.metadata)})
    limits = limits_for(meta.get("scene"))  # type: ignore[arg-type]
    streams = [check(s, colmap, limits, notes) for s in streams]
    columns: dict[str, np.ndarray] = {}
    kinds: dict[str, str] = {}
    first = streams[0].time.values
    same = all(s.time.values.shape == first.shape and np.array_equal(s.time.values, first) for s in streams)
    resampled_from = None
    if same and resample.is_regular(first):
        time = first
        for s in streams:
            for c in s.columns:
                columns[c.key], kinds[c.key] = c.values, c.kind
    else:
        start = max(float(s.time.values[0]) for s in streams)
        stop = min(float(s.time.values[-1]) for s in streams)
        if stop - start < 1e-3:
            raise RecordingError(file, f"the topics or columns do not overlap in time (common span {start:.6g} to "
                                       f"{stop:.6g} s)")
        time = resample.grid(start, stop)
        rates = []
        for s in streams:
            rates.append(f"{s.name}: {resample.describe(s.time.values)}")
            for c in s.columns:
                held = c.kind in ("command", "extra")
                way = resample.hold if held else resample.linear
                columns[c.key], kinds[c.key] = way(s.time.values, c.values, time), c.kind
        resampled_from = 1.0 / float(np.median(np.diff(streams[0].time.values)))
        notes.append(f"resampled to 1 kHz ({len(time)} samples from {time[0]:.6g} to {time[-1]:.6g} s; "
                     f"{'; '.join(rates)}): commands held (zero-order), measurements interpolated linearly")
    extras = {k: v for k, v in columns.items() if kinds[k] == "extra"}
    if extras:
        notes.append(f"extra columns kept in metadata.extras: {', '.join(extras)}")

    def pair(a: str, b: str) -> np.ndarray | None:
        return np.column_stack([columns[a], columns[b]]) if a in columns else None

    pressures = None
    if "p_hip_A_Pa" in columns:
        pressures = np.stack([pair("p_hip_A_Pa", "p_hip_B_Pa"), pair("p_knee_A_Pa", "p_knee_B_Pa")], axis=1)
    metadata = Metadata(source=file, format=fmt, scene=meta.get("scene"),  # type: ignore[arg-type]
                        controller=meta.get("controller"), gains=meta.get("gains"),  # type: ignore[arg-type]
                        sensors=tuple(meta.get("sensors", ())), notes=tuple(notes),  # type: ignore[arg-type]
                        extras=extras, resampled_from_hz=resampled_from)
    return Recording(time=time, u=pair("u_hip", "u_knee"), q=pair("q_hip_rad", "q_knee_rad"), pressures=pressures,
                     supply_pressure=columns.get("p_supply_Pa"), reference=pair("ref_hip_rad", "ref_knee_rad"),
                     slider_height=columns.get("slider_height_m"), metadata=metadata)


def _metadata(file: str, meta: Mapping[str, object]) -> dict[str, object]:
    unknown = set(meta) - set(_METADATA_KEYS)
    if unknown:
        raise RecordingError(file, f"unknown metadata keys {sorted(unknown)} (known: {list(_METADATA_KEYS)})")
    scene = meta.get("scene")
    if scene is not None and scene not in SCENES:
        raise RecordingError(file, f"metadata scene must be one of {list(SCENES)} (or left out), got {scene!r}")
    sensors = meta.get("sensors", ())
    if isinstance(sensors, str):
        sensors = (sensors,)
    if not isinstance(sensors, (list, tuple)) or not all(isinstance(s, str) for s in sensors):
        raise RecordingError(file, f"metadata sensors must be a text or a list of texts, got {sensors!r}")
    out = dict(meta)
    out["sensors"] = tuple(sensors)
    return out
