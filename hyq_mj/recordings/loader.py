"""``load``: one entry point for every format, chosen by the file's extension (or a ROS 2 bag's folder)."""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping

from hyq_mj.recordings import csv, npz, rosbag
from hyq_mj.recordings.base import Recording
from hyq_mj.recordings.columns import resolve
from hyq_mj.recordings.errors import RecordingError

CSV_SUFFIXES = (".csv", ".tsv", ".txt", ".dat")


def load(path: str | os.PathLike[str], *, columns: Mapping[str, object] | None = None,
         topics: Mapping[str, object] | None = None) -> Recording:
    """Read, validate and return the recording at ``path``, in SI units, model convention, at 1 kHz.

    Formats: CSV (``.csv``, ``.tsv``, ``.txt``, ``.dat``; the layout ``python -m hyq_mj.run`` writes), NPZ
    (``.npz``), ROS 1 bag (``.bag``), ROS 2 bag (its folder, sqlite3 or MCAP storage; a ``.db3`` or ``.mcap`` file
    inside one stands for its folder).

    Args:
      path: the file, or a ROS 2 bag's folder.
      columns: a column and unit map in the sidecar's JSON form (``hyq_mj.recordings.columns``); without it the
        sidecar ``<path>.json`` is used if it exists, else the canonical names and SI units.
      topics: bag role -> topic name (or ``{"topic", "unit", "reference"}``), over the map's topics.

    Returns the ``Recording``; ``metadata.notes`` says what was done (map used, values filled, resampling).
    Raises ``RecordingError`` (a ``ValueError``) with a one-line message naming the file, the column, the row and
    the problem. The file is only read, never written.
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise RecordingError(str(path), "no such file or folder")
    notes: list[str] = []
    suffix = path.suffix.lower()
    if path.is_file() and suffix in (".mcap", ".db3"):
        if not (path.parent / "metadata.yaml").is_file():
            raise RecordingError(str(path), f"a bare {suffix} file without the bag's metadata.yaml beside it; give the "
                                            "ROS 2 bag's folder")
        notes.append(f"read the ROS 2 bag folder {path.parent.name} that holds {path.name}")
        path = path.parent
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise RecordingError(str(path), "a folder without metadata.yaml, so not a ROS 2 bag; give a recording file "
                                            "(.csv, .npz, .bag) or a ROS 2 bag's folder")
        return rosbag.read(path, resolve(path, columns, topics, notes), notes)
    colmap = resolve(path, columns, topics, notes)
    try:
        if suffix in CSV_SUFFIXES:
            return csv.read(path, colmap, notes)
        if suffix == ".npz":
            return npz.read(path, colmap, notes)
    except OSError as error:
        raise RecordingError(str(path), f"cannot be read ({error.strerror or error})") from None
    if suffix == ".bag":
        return rosbag.read(path, colmap, notes)
    raise RecordingError(str(path), f"unknown format {suffix or '(no extension)'!r}: known are "
                                    f"{', '.join(CSV_SUFFIXES)}, .npz, .bag and ROS 2 bag folders")
