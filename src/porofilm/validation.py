"""Small checks shared by every frozen parameter object.

Each raises :class:`porofilm.errors.InputError` naming the field and the allowed range.
"""

from __future__ import annotations

import math

from porofilm.errors import InputError


def check_positive(field: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is a finite number > 0, else raise InputError."""
    if not _is_finite_number(value) or value <= 0:
        raise InputError(field, value, f"must be a finite number > 0{_unit(unit)}")
    return float(value)


def check_non_negative(field: str, value: float, unit: str = "") -> float:
    """Return ``value`` if it is a finite number >= 0, else raise InputError."""
    if not _is_finite_number(value) or value < 0:
        raise InputError(field, value, f"must be a finite number >= 0{_unit(unit)}")
    return float(value)


def check_range(field: str, value: float, low: float, high: float, unit: str = "") -> float:
    """Return ``value`` if low <= value <= high, else raise InputError."""
    if not _is_finite_number(value) or not (low <= value <= high):
        raise InputError(field, value, f"must lie in [{low:g}, {high:g}]{_unit(unit)}")
    return float(value)


def check_int_range(field: str, value: int, low: int, high: int) -> int:
    """Return ``value`` if it is an integer with low <= value <= high, else raise InputError."""
    if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
        raise InputError(field, value, f"must be an integer in [{low}, {high}]")
    if not (low <= int(value) <= high):
        raise InputError(field, value, f"must be an integer in [{low}, {high}]")
    return int(value)


def check_choice(field: str, value: str, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise InputError."""
    if value not in choices:
        raise InputError(field, value, f"must be one of {', '.join(choices)}")
    return value


def _is_finite_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""
