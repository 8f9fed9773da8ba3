"""The one error a recording raises: a one-line message that names the file, the column, the row, the value, the
unit and the problem."""

from __future__ import annotations


class RecordingError(ValueError):
    """A recording that cannot be read or fails validation.

    The message reads ``FILE: column 'NAME', ROW, value VALUE UNIT: PROBLEM`` (the parts that do not apply are left
    out) and is always one line. The parts are kept as attributes for programs.

    Attributes:
      file: the recording's file (or folder, for a ROS 2 bag), as given.
      problem: what is wrong, and where it helps, what to do about it.
      column: the column (or topic and field) as the file names it, or None.
      row: where in the column, as the file counts (``"row 17 (line 18)"``, ``"index 16"``, ``"message 17"``), or
        None.
      value: the offending value as found in the file, or None.
      unit: the unit of ``value`` as the file gives it, or None.
    """

    def __init__(
        self,
        file: str,
        problem: str,
        *,
        column: str | None = None,
        row: str | None = None,
        value: object = None,
        unit: str | None = None,
    ) -> None:
        self.file = str(file)
        self.problem = " ".join(str(problem).split())
        self.column = column
        self.row = row
        self.value = value
        self.unit = unit
        where = []
        if column is not None:
            where.append(f"column {column!r}")
        if row is not None:
            where.append(row)
        if value is not None:
            shown = f"{value:.6g}" if isinstance(value, float) else repr(value) if isinstance(value, str) else str(value)
            where.append(f"value {shown}" + (f" {unit}" if unit else ""))
        location = f"{self.file}: " + (", ".join(where) + ": " if where else "")
        super().__init__(" ".join((location + self.problem).split()))
