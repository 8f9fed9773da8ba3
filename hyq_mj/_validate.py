"""Small checks shared by the parameter records: every failure names the record, the field, the value and the unit."""

from __future__ import annotations

import json
import math
import numbers
import pathlib


def _name(record: object, field: str) -> str:
    return f"{type(record).__name__}.{field}"


def number(value: object) -> bool:
    """A real number (Python or numpy), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(float(value))


def positive(record: object, field: str, unit: str) -> None:
    """Raise ``ValueError`` unless ``record.field`` is a finite number > 0."""
    value = getattr(record, field)
    if not (number(value) and value > 0):
        raise ValueError(f"{_name(record, field)} must be a finite number > 0 {unit}, got {value!r}")


def non_negative(record: object, field: str, unit: str) -> None:
    """Raise ``ValueError`` unless ``record.field`` is a finite number >= 0."""
    value = getattr(record, field)
    if not (number(value) and value >= 0):
        raise ValueError(f"{_name(record, field)} must be a finite number >= 0 {unit}, got {value!r}")


def in_range(record: object, field: str, low: float, high: float, unit: str) -> None:
    """Raise ``ValueError`` unless ``low <= record.field < high``."""
    value = getattr(record, field)
    if not (number(value) and low <= value < high):
        raise ValueError(f"{_name(record, field)} must lie in [{low}, {high}) {unit}, got {value!r}")


def less_than(record: object, small: str, large: str) -> None:
    """Raise ``ValueError`` unless ``record.small < record.large``."""
    a, b = getattr(record, small), getattr(record, large)
    if not a < b:
        raise ValueError(f"{_name(record, small)} ({a!r}) must be smaller than {_name(record, large)} ({b!r})")


def whole(value: object, name: str, minimum: int) -> int:
    """``value`` as an int if it is a whole number (Python or numpy, not a bool) >= ``minimum``, else ValueError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def pair(value: object, name: str, unit: str) -> tuple[float, float]:
    """Two finite numbers (hip, knee) as floats, else a ValueError naming ``name``."""
    try:
        items = [float(v) for v in value]  # type: ignore[union-attr]
    except (TypeError, ValueError):
        items = []
    if len(items) != 2 or isinstance(value, (str, bytes)) or not all(math.isfinite(v) for v in items):
        raise ValueError(f"{name} must be two finite numbers (hip, knee) in {unit}, got {value!r}")
    return items[0], items[1]


def read_json(path: "str | pathlib.Path") -> object:
    """The JSON document in the text file ``path``; a missing, unreadable or malformed file is a ``ValueError``
    whose message says which (``no such file``, ``cannot be read as a text file (...)``, ``not valid JSON (...)``),
    for the caller to prefix with the option or file it came from."""
    try:
        return json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError("no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"cannot be read as a text file ({error})") from None
    except json.JSONDecodeError as error:
        raise ValueError(f"not valid JSON ({error})") from None
