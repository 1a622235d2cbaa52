"""Small checks shared by every frozen parameter object.

Each raises :class:`porofilm.errors.InputError` naming the field and the allowed range.
"""

from __future__ import annotations

import math
from pathlib import Path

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


def check_output_dir(field: str, text: str | Path) -> Path:
    """``text`` as a directory to write into: refused when empty or naming an existing file
    (it may exist as a directory; it is not created here)."""
    if str(text).strip() == "":
        raise InputError(field, str(text), "must name a directory (an empty name would write into the current one)")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise InputError(field, str(path), "must be a directory or a new name, not an existing file")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise InputError(field, str(path), f"cannot be created: {parent} is a file")
    return path


def _is_finite_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""
