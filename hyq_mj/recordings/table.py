"""The loaders' common ground: a stream of columns as read from a file, and how rows are named in messages."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from hyq_mj.recordings.columns import FIELDS, GROUPS, REQUIRED, ColumnMap
from hyq_mj.recordings.errors import RecordingError


@dataclasses.dataclass(frozen=True)
class Column:
    """One quantity as read from a file.

    Attributes:
      key: the canonical name (``hyq_mj.recordings.columns.FIELDS``), or the file's name for an extra column.
      label: how messages name it: the file's column name, or ``"/topic hip position"`` for a bag.
      raw: (N,) values as in the file (NaN where a cell was empty).
      unit: the file's unit of ``raw``, for messages.
      values: (N,) SI units, absolute pressure, model convention.
    """

    key: str
    label: str
    raw: np.ndarray
    unit: str
    values: np.ndarray

    @property
    def kind(self) -> str:
        """``time``, ``angle``, ``command``, ``pressure``, ``length``, or ``extra``."""
        return FIELDS.get(self.key, "extra")


@dataclasses.dataclass(frozen=True)
class Stream:
    """Columns that share one time base (a table, or one topic of a bag).

    Attributes:
      file: the file, for messages.
      time: the time column (``key`` ``time_s``).
      columns: the other columns, each (N,) like ``time``.
      rows: how rows are counted in messages: ``"row"`` (1-based data rows, with the file line if ``lines``),
        ``"index"`` (0-based array index) or ``"message"`` (1-based message on the topic).
      lines: (N,) the file line of each row, or None.
      name: the stream in notes (``"the file"``, or the topic).
    """

    file: str
    time: Column
    columns: tuple[Column, ...]
    rows: str = "row"
    lines: np.ndarray | None = None
    name: str = "the file"

    def row(self, i: int) -> str:
        """Row ``i`` (0-based) as messages name it."""
        if self.rows == "index":
            return f"index {i}"
        if self.rows == "message":
            return f"message {i + 1}"
        return f"row {i + 1}" + (f" (line {int(self.lines[i])})" if self.lines is not None else "")

    def error(self, column: Column | None, i: int | None, problem: str, *, value: bool = True) -> RecordingError:
        """A ``RecordingError`` at ``column`` and row ``i``, showing the file's value there unless ``value`` is
        False."""
        shown = None
        if value and column is not None and i is not None:
            raw = column.raw[i]
            shown = float(raw) if np.isfinite(raw) else str(raw)
        return RecordingError(self.file, problem, column=None if column is None else column.label,
                              row=None if i is None else self.row(i), value=shown,
                              unit=None if column is None or shown is None or isinstance(shown, str) else column.unit)

    def replace_values(self, values: dict[str, np.ndarray]) -> Stream:
        """The same stream with the SI ``values`` of the columns named in ``values`` (by key) replaced."""
        columns = tuple(dataclasses.replace(c, values=values[c.key]) if c.key in values else c for c in self.columns)
        return dataclasses.replace(self, columns=columns)


def select(file: str, names: Sequence[str], colmap: ColumnMap, *, what: str = "column") -> dict[str, int]:
    """Canonical key -> position in ``names`` (the file's column names) for every quantity the file has.

    Raises ``RecordingError`` for a duplicated name, a missing required column, a column the map names but the file
    lacks, and an optional group present in part.
    """
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen:
            raise RecordingError(file, f"appears twice ({what}s {seen[name] + 1} and {i + 1}); each quantity must "
                                       f"come once", column=name)
        seen[name] = i
    found = {key: seen[spec.name] for key, spec in colmap.specs.items() if spec.name in seen}
    listed = ", ".join(list(names)[:16]) + (", ..." if len(names) > 16 else "")
    hint = (f"the file has: {listed}; give the names in a sidecar {_sidecar(file)} or the columns argument"
            if colmap.origin == "the defaults" else f"the file has: {listed}; the names come from {colmap.origin}")
    for key in REQUIRED + tuple(sorted(colmap.named)):
        if key not in found:
            raise RecordingError(file, f"missing (the {key} {what} is required; {hint})",
                                 column=colmap.specs[key].name)
    for group, keys in GROUPS.items():
        have = [k for k in keys if k in found]
        if have and len(have) != len(keys):
            lacking = next(k for k in keys if k not in found)
            raise RecordingError(file, f"missing while {', '.join(colmap.specs[k].name for k in have)} "
                                       f"{'is' if len(have) == 1 else 'are'} present: the {group} come all or none "
                                       f"({hint})", column=colmap.specs[lacking].name)
    return found


def _sidecar(file: str) -> str:
    return file.replace("\\", "/").rstrip("/").rsplit("/", 1)[-1] + ".json"
