"""CSV recordings: a header line of column names, then one row per sample.

The canonical layout is what ``python -m hyq_mj.run`` writes (``hyq_mj.experiments.outputs.CSV_COLUMNS``); other layouts come
through a column and unit map (``hyq_mj.recordings.columns``). The delimiter is the map's or, failing that, the first
of ``,`` ``;`` tab found in the header (else whitespace). Lines starting with ``#`` and blank lines are skipped; an
empty cell is a missing value. Columns besides the canonical ones are kept in ``metadata.extras`` if numeric.
"""

from __future__ import annotations

import pathlib

import numpy as np

from hyq_mj.recordings.assemble import recording
from hyq_mj.recordings.base import Recording
from hyq_mj.recordings.columns import FIELDS, ColumnMap
from hyq_mj.recordings.errors import RecordingError
from hyq_mj.recordings.table import Column, Stream, select


def read(path: pathlib.Path, colmap: ColumnMap, notes: list[str]) -> Recording:
    """The recording in the CSV file ``path``, read with ``colmap``; what was done is appended to ``notes``."""
    file = str(path)
    data = path.read_bytes()
    if not data.strip():
        raise RecordingError(file, "the file is empty")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise RecordingError(file, f"not a text file: byte {error.start} is not UTF-8; a CSV recording is expected "
                                   "(for NPZ or a bag use the .npz or .bag name)") from None
    lines = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise RecordingError(file, "the file has no header and no data (only blank or comment lines)")
    header_line, header = lines[0]
    delimiter = colmap.delimiter or next((d for d in (",", ";", "\t") if d in header), None)
    names = [n.strip().strip('"').strip("'") for n in header.split(delimiter)]
    if all(_is_number(n) for n in names):
        raise RecordingError(file, f"line {header_line} holds numbers, not column names: the first line must be the "
                                   "header")
    for i, name in enumerate(names):
        if not name:
            raise RecordingError(file, f"column {i + 1} of the header (line {header_line}) has no name")
    rows = []
    for number, line in lines[1:]:
        fields = line.split(delimiter)
        if len(fields) != len(names):
            raise RecordingError(file, f"{len(fields)} fields, the header has {len(names)} "
                                       f"(delimiter {delimiter or 'whitespace'!r})",
                                 row=f"row {len(rows) + 1} (line {number})")
        rows.append(fields)
    line_numbers = np.array([number for number, _ in lines[1:]], dtype=int)
    found = select(file, names, colmap)
    by_position = {i: key for key, i in found.items()}
    cells = list(zip(*rows)) if rows else [()] * len(names)
    columns: list[Column] = []
    time: Column | None = None
    for i, name in enumerate(names):
        key = by_position.get(i)
        if key is None and name in FIELDS:
            continue  # a canonical name that the map moved elsewhere
        raw = _numbers(file, name, cells[i], line_numbers, required=key is not None)
        if raw is None:
            notes.append(f"column {name!r} is not numeric and was skipped")
            continue
        if key is None:
            columns.append(Column(key=name, label=name, raw=raw, unit="", values=raw))
            continue
        column = Column(key=key, label=name, raw=raw, unit=colmap.unit(key), values=colmap.to_si(key, raw))
        if key == "time_s":
            time = column
        else:
            columns.append(column)
    assert time is not None
    stream = Stream(file=file, time=time, columns=tuple(columns), rows="row", lines=line_numbers)
    return recording(file, "csv", [stream], colmap, notes)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numbers(file: str, name: str, cells: tuple[str, ...], lines: np.ndarray, *, required: bool) -> np.ndarray | None:
    """(N,) floats of one column, NaN for empty cells; a non-numeric cell is an error in a ``required`` column and
    makes an extra column None."""
    try:
        return np.array(cells, dtype=float)
    except ValueError:
        pass
    out = np.empty(len(cells))
    for i, cell in enumerate(cells):
        text = cell.strip().strip('"')
        if not text:
            out[i] = np.nan
            continue
        try:
            out[i] = float(text)
        except ValueError:
            if not required:
                return None
            raise RecordingError(file, "not a number", column=name, row=f"row {i + 1} (line {int(lines[i])})",
                                 value=cell.strip()) from None
    return out
