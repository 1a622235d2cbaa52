"""Design spaces: named integer and float parameters and their map to the unit cube.

A design is a mapping ``{name: value}``. The unit-cube coordinate of a float parameter on
[low, high] is u = (x - low) / (high - low); an integer parameter on {low, ..., high} takes
u = (k - low) / (high - low), so its values sit on an evenly spaced grid of the cube's edge.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from porofilm.errors import InputError
from porofilm.families import family


def _check_name(field: str, name: str) -> str:
    if not isinstance(name, str) or not name.isidentifier():
        raise InputError(field, name, "must be a non-empty identifier")
    return name


@dataclass(frozen=True)
class IntParam:
    """An integer parameter taking every value in {low, ..., high} (inclusive)."""

    name: str
    low: int
    high: int

    def __post_init__(self) -> None:
        _check_name("IntParam.name", self.name)
        for field, value in (("low", self.low), ("high", self.high)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(f"IntParam.{field}", value, "must be an integer")
        if self.high < self.low:
            raise InputError("IntParam.high", self.high, f"must be >= low = {self.low}")

    @property
    def values(self) -> np.ndarray:
        """All admissible values, shape (high - low + 1,)."""
        return np.arange(self.low, self.high + 1)

    def to_unit(self, value: float) -> float:
        if self.high == self.low:
            return 0.0
        return (float(value) - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> int:
        """The nearest admissible integer to the unit coordinate ``u`` in [0, 1]."""
        value = self.low + float(np.clip(u, 0.0, 1.0)) * (self.high - self.low)
        return int(np.clip(math.floor(value + 0.5), self.low, self.high))

    def from_uniform(self, u: float) -> int:
        """An integer from a uniform draw ``u`` in [0, 1), each value equally likely."""
        count = self.high - self.low + 1
        return int(self.low + min(int(math.floor(float(u) * count)), count - 1))

    def check(self, value: object) -> int:
        if isinstance(value, bool) or not isinstance(value, int | np.integer | float):
            raise InputError(self.name, value, f"must be an integer in [{self.low}, {self.high}]")
        if value != int(value) or not (self.low <= int(value) <= self.high):
            raise InputError(self.name, value, f"must be an integer in [{self.low}, {self.high}]")
        return int(value)


@dataclass(frozen=True)
class FloatParam:
    """A continuous parameter on the closed interval [low, high]."""

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        _check_name("FloatParam.name", self.name)
        for field, value in (("low", self.low), ("high", self.high)):
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise InputError(f"FloatParam.{field}", value, "must be a finite number")
        if not self.high > self.low:
            raise InputError("FloatParam.high", self.high, f"must be > low = {self.low}")

    def to_unit(self, value: float) -> float:
        return (float(value) - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        return float(self.low + float(np.clip(u, 0.0, 1.0)) * (self.high - self.low))

    def from_uniform(self, u: float) -> float:
        return self.from_unit(u)

    def check(self, value: object) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
            raise InputError(self.name, value, f"must be a number in [{self.low:g}, {self.high:g}]")
        if not math.isfinite(float(value)) or not (self.low <= float(value) <= self.high):
            raise InputError(self.name, value, f"must be a number in [{self.low:g}, {self.high:g}]")
        return float(value)


Param = IntParam | FloatParam


@dataclass(frozen=True)
class DesignSpace:
    """An ordered set of parameters; the order fixes the columns of unit-cube arrays."""

    params: tuple[Param, ...]

    def __post_init__(self) -> None:
        params = tuple(self.params)
        object.__setattr__(self, "params", params)
        if not params:
            raise InputError("DesignSpace.params", params, "must hold at least one parameter")
        for p in params:
            if not isinstance(p, IntParam | FloatParam):
                raise InputError("DesignSpace.params", p, "must be IntParam or FloatParam objects")
        names = [p.name for p in params]
        if len(set(names)) != len(names):
            raise InputError("DesignSpace.params", names, "parameter names must be distinct")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    @property
    def dim(self) -> int:
        return len(self.params)

    @property
    def integer_columns(self) -> tuple[int, ...]:
        return tuple(i for i, p in enumerate(self.params) if isinstance(p, IntParam))

    def integer_grid_unit(self) -> np.ndarray:
        """Every combination of the integer parameters, as unit coordinates.

        Shape (n_combinations, n_integer_params); (1, 0) when there is no integer parameter.
        """
        ints = [p for p in self.params if isinstance(p, IntParam)]
        if not ints:
            return np.zeros((1, 0))
        axes = [[p.to_unit(v) for v in p.values] for p in ints]
        return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(ints))

    def check(self, design: Mapping[str, object]) -> dict[str, int | float]:
        """Validate a design; return it with exact Python int/float values."""
        missing = set(self.names) - set(design)
        extra = set(design) - set(self.names)
        if missing or extra:
            raise InputError("design", dict(design), f"must have exactly the parameters {', '.join(self.names)}")
        return {p.name: p.check(design[p.name]) for p in self.params}

    def to_unit(self, design: Mapping[str, float]) -> np.ndarray:
        """Unit-cube coordinates of one design, shape (dim,)."""
        return np.array([p.to_unit(design[p.name]) for p in self.params], dtype=float)

    def from_unit(self, u: Sequence[float]) -> dict[str, int | float]:
        """The design at unit coordinates ``u`` (shape (dim,)); integers rounded to nearest."""
        return {p.name: p.from_unit(x) for p, x in zip(self.params, u, strict=True)}

    def from_uniform(self, u: Sequence[float]) -> dict[str, int | float]:
        """A design from a uniform draw on [0, 1)^dim, each integer value equally likely."""
        return {p.name: p.from_uniform(x) for p, x in zip(self.params, u, strict=True)}


def family_space(name: str) -> DesignSpace:
    """The design space of a registered scaffold family (:mod:`porofilm.families`; SPEC
    section 8): n_unit an integer and d_bar a number, each in the family's range."""
    entry = family(name)
    return DesignSpace((IntParam("n_unit", *entry.n_unit_range), FloatParam("d_bar", *entry.d_bar_range)))
