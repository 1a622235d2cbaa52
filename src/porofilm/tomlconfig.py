"""Build frozen parameter dataclasses from TOML tables, rejecting unknown or mistyped fields."""

from __future__ import annotations

import dataclasses
import tomllib
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from porofilm.errors import InputError

T = TypeVar("T")


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file; a syntax error becomes an InputError naming the file."""
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise InputError("scenario", str(path), "must be an existing TOML file or a named scenario") from None
    except IsADirectoryError:
        raise InputError("scenario", str(path), "must be a TOML file, not a folder") from None
    except UnicodeDecodeError as error:
        raise InputError("scenario", str(path), f"must be a UTF-8 text TOML file (byte {error.start} is not UTF-8)") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError("scenario", str(path), f"is not valid TOML ({error})") from None


def build(cls: type[T], table: Mapping[str, Any] | None, section: str) -> T:
    """Instantiate dataclass ``cls`` from ``table``; ``section`` prefixes field names in errors.

    Lists become tuples; ints are accepted where floats are expected; nested dataclass fields
    are built recursively. Unknown keys raise InputError listing the allowed ones.
    """
    table = dict(table or {})
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(table) - set(fields))
    if unknown:
        allowed = ", ".join(sorted(fields))
        raise InputError(f"{section}.{unknown[0]}", table[unknown[0]], f"unknown field; allowed fields: {allowed}")
    kwargs = {}
    for name, value in table.items():
        kwargs[name] = _coerce(hints[name], value, f"{section}.{name}")
    return cls(**kwargs)


def _coerce(hint: Any, value: Any, field: str) -> Any:
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, Mapping):
            raise InputError(field, value, f"must be a table [{field.removeprefix('scenario.')}] of fields")
        return build(hint, value, field)
    origin = typing.get_origin(hint)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(field, value, "must be a number")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(field, value, "must be an integer")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise InputError(field, value, "must be true or false")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise InputError(field, value, "must be a string")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise InputError(field, value, "must be a list")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], item, f"{field}[{k}]") for k, item in enumerate(value))
        if len(args) != len(value):
            raise InputError(field, value, f"must be a list of {len(args)} values")
        return tuple(_coerce(a, item, f"{field}[{k}]") for k, (a, item) in enumerate(zip(args, value)))
    if origin in (typing.Union, getattr(__import__("types"), "UnionType")):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        for arg in args:
            try:
                return _coerce(arg, value, field)
            except InputError:
                continue
        raise InputError(field, value, f"must be one of the types {', '.join(getattr(a, '__name__', str(a)) for a in args)}")
    return value
