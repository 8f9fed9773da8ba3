"""NPZ recordings: one 1-D array per column, with the CSV's names (``time_s``, ``q_hip_rad``, ...; or a column map's).

An optional ``metadata`` entry holds a JSON object (as a string) with ``scene``, ``controller``, ``gains``,
``sensors``; the column map's metadata overrides it. Pickled (object) arrays are refused.
"""

from __future__ import annotations

import json
import pathlib
import zipfile
import zlib

import numpy as np

from hyq_mj.recordings.assemble import recording
from hyq_mj.recordings.base import Recording
from hyq_mj.recordings.columns import FIELDS, ColumnMap
from hyq_mj.recordings.errors import RecordingError
from hyq_mj.recordings.table import Column, Stream, select

METADATA_KEY = "metadata"


def read(path: pathlib.Path, colmap: ColumnMap, notes: list[str]) -> Recording:
    """The recording in the NPZ file ``path``, read with ``colmap``; what was done is appended to ``notes``."""
    file = str(path)
    with path.open("rb") as handle:
        magic = handle.read(6)
    if not magic:
        raise RecordingError(file, "the file is empty")
    if magic == b"\x93NUMPY":
        raise RecordingError(file, "a single .npy array, not an NPZ archive of named columns")
    if not magic.startswith(b"PK\x03\x04"):
        raise RecordingError(file, "not an NPZ archive (a zip of .npy arrays, as numpy.savez writes)")
    try:
        archive = np.load(path, allow_pickle=False)
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as error:
        raise RecordingError(file, f"a damaged or truncated NPZ archive ({error})") from None
    with archive:
        names = [n for n in archive.files if n != METADATA_KEY]
        if not names:
            raise RecordingError(file, "the archive holds no arrays")
        embedded = _embedded(file, archive) if METADATA_KEY in archive.files else None
        found = select(file, names, colmap, what="array")
        arrays = {}
        for name in names:
            key = next((k for k, i in found.items() if names[i] == name), None)
            if key is None and name in FIELDS:
                continue
            try:
                array = archive[name]
            except ValueError:
                raise RecordingError(file, "holds Python objects (pickled), which are not read; store numbers",
                                     column=name) from None
            except (zipfile.BadZipFile, zlib.error, OSError, EOFError) as error:
                raise RecordingError(file, f"cannot be read ({error})", column=name) from None
            if array.dtype.kind not in "fiub":
                if key is None:
                    notes.append(f"array {name!r} is not numeric ({array.dtype}) and was skipped")
                    continue
                raise RecordingError(file, f"not numeric (dtype {array.dtype}); numbers are expected", column=name)
            if array.ndim != 1:
                if key is None:
                    notes.append(f"array {name!r} is not one-dimensional {array.shape} and was skipped")
                    continue
                raise RecordingError(file, f"must be one-dimensional, one value per sample, got shape {array.shape}",
                                     column=name)
            arrays[name] = (key, array.astype(float))
    time_name = colmap.specs["time_s"].name
    n = arrays[time_name][1].shape[0]
    columns = []
    for name, (key, raw) in arrays.items():
        if raw.shape[0] != n:
            raise RecordingError(file, f"has {raw.shape[0]} values, {time_name} has {n}; every array needs one value "
                                       "per sample", column=name)
        if key is None:
            columns.append(Column(key=name, label=name, raw=raw, unit="", values=raw))
        elif key != "time_s":
            columns.append(Column(key=key, label=name, raw=raw, unit=colmap.unit(key), values=colmap.to_si(key, raw)))
    time_raw = arrays[time_name][1]
    time = Column(key="time_s", label=time_name, raw=time_raw, unit=colmap.unit("time_s"),
                  values=colmap.to_si("time_s", time_raw))
    stream = Stream(file=file, time=time, columns=tuple(columns), rows="index")
    return recording(file, "npz", [stream], colmap, notes, embedded=embedded)


def _embedded(file: str, archive: np.lib.npyio.NpzFile) -> dict[str, object]:
    try:
        value = archive[METADATA_KEY]
        meta = json.loads(str(value.item()) if value.ndim == 0 else "")
    except (ValueError, json.JSONDecodeError) as error:
        raise RecordingError(file, f"must be a JSON object stored as a string ({error})", column=METADATA_KEY) from None
    if not isinstance(meta, dict):
        raise RecordingError(file, "must be a JSON object stored as a string", column=METADATA_KEY)
    return meta
