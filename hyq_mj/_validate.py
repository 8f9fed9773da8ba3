"""Small checks shared by the parameter records: every failure names the record, the field, the value and the unit."""

from __future__ import annotations

import math


def _name(record: object, field: str) -> str:
    return f"{type(record).__name__}.{field}"


def positive(record: object, field: str, unit: str) -> None:
    """Raise ``ValueError`` unless ``record.field`` is a finite number > 0."""
    value = getattr(record, field)
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{_name(record, field)} must be a finite number > 0 {unit}, got {value!r}")


def non_negative(record: object, field: str, unit: str) -> None:
    """Raise ``ValueError`` unless ``record.field`` is a finite number >= 0."""
    value = getattr(record, field)
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{_name(record, field)} must be a finite number >= 0 {unit}, got {value!r}")


def in_range(record: object, field: str, low: float, high: float, unit: str) -> None:
    """Raise ``ValueError`` unless ``low <= record.field < high``."""
    value = getattr(record, field)
    if not (isinstance(value, (int, float)) and math.isfinite(value) and low <= value < high):
        raise ValueError(f"{_name(record, field)} must lie in [{low}, {high}) {unit}, got {value!r}")


def less_than(record: object, small: str, large: str) -> None:
    """Raise ``ValueError`` unless ``record.small < record.large``."""
    a, b = getattr(record, small), getattr(record, large)
    if not a < b:
        raise ValueError(f"{_name(record, small)} ({a!r}) must be smaller than {_name(record, large)} ({b!r})")
