"""Goals on named quantities, written as a user types them: constraints such as
``"throat_diameter_m >= 1e-6"`` and objectives such as ``"n_bio,min:solid_fraction"``.

A :class:`Constraint` compares one quantity (a geometry metric known before a run, or a run
observable) with a number; :func:`parse_constraint` reads the text form and names what is wrong
with a bad one; :func:`parse_objectives` reads a list of quantities to optimize. The optimizer
evaluates constraints on a mapping of quantities; which quantities exist is the caller's
business (the design families' metrics live above the optimizer).
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Mapping
from dataclasses import dataclass

from porofilm.errors import InputError

COMPARISONS = {"<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt}
_PATTERN = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|<|>)\s*([-+0-9.eE]+)\s*$")


@dataclass(frozen=True)
class Constraint:
    """``quantity comparison bound``, e.g. throat_diameter_m >= 1e-6 (units those of the
    quantity)."""

    quantity: str
    comparison: str
    bound: float

    def __post_init__(self) -> None:
        if self.comparison not in COMPARISONS:
            raise InputError("constraint comparison", self.comparison, "must be one of <=, >=, <, >")
        if not math.isfinite(self.bound):
            raise InputError("constraint bound", self.bound, "must be a finite number")

    def holds(self, quantities: Mapping[str, float]) -> bool:
        """Whether the constraint holds for ``quantities`` (which must name its quantity)."""
        if self.quantity not in quantities:
            raise InputError("constraint", self.quantity, f"must name a known quantity: {', '.join(sorted(quantities))}")
        return bool(COMPARISONS[self.comparison](float(quantities[self.quantity]), self.bound))

    def slack(self, quantities: Mapping[str, float]) -> float:
        """How far inside the allowed side the quantity lies (negative: violated), in its units."""
        value = float(quantities[self.quantity])
        return self.bound - value if self.comparison in ("<=", "<") else value - self.bound

    def __str__(self) -> str:
        return f"{self.quantity} {self.comparison} {self.bound:g}"


def parse_constraint(text: str) -> Constraint:
    """The constraint written as ``"NAME OP NUMBER"`` with OP one of <=, >=, <, >."""
    match = _PATTERN.match(text) if isinstance(text, str) else None
    if match is None:
        raise InputError("constraint", text, 'must read "NAME OP NUMBER" with OP one of <=, >=, <, > '
                                             '(e.g. "throat_diameter_m >= 1e-6")')
    name, comparison, number = match.groups()
    try:
        bound = float(number)
    except ValueError:
        raise InputError("constraint", text, f"must end in a number, not {number!r}") from None
    return Constraint(name, comparison, bound)


def all_hold(constraints: tuple[Constraint, ...], quantities: Mapping[str, float]) -> bool:
    """Whether every constraint holds for ``quantities``."""
    return all(c.holds(quantities) for c in constraints)


DIRECTION_PREFIXES = {"max": "maximize", "min": "minimize"}


def parse_objectives(text: str, defaults: Mapping[str, str]) -> dict[str, str]:
    """Objectives written as ``"NAME,NAME,..."``, two or more, each optionally prefixed
    ``max:`` or ``min:``; ``defaults``: the allowed names -> the direction a name without a
    prefix gets. Returns name -> "maximize" or "minimize", in the order given."""
    allowed = ", ".join(defaults)
    parts = [part.strip() for part in text.split(",")] if isinstance(text, str) else []
    objectives: dict[str, str] = {}
    for part in parts:
        prefix, _, name = part.rpartition(":")
        if prefix and prefix not in DIRECTION_PREFIXES:
            raise InputError("objectives", part, "may be prefixed only by max: or min:")
        if name not in defaults:
            raise InputError("objectives", name, f"must be one of: {allowed}")
        if name in objectives:
            raise InputError("objectives", text, f"names {name} twice")
        objectives[name] = DIRECTION_PREFIXES[prefix] if prefix else defaults[name]
    if len(objectives) < 2:
        raise InputError("objectives", text, f"must name two or more of {allowed}, separated by commas")
    return objectives


def check_quantity_names(constraints: tuple[Constraint, ...], allowed) -> tuple[Constraint, ...]:
    """``constraints``, each of which must bound one of the ``allowed`` quantity names."""
    for constraint in constraints:
        if constraint.quantity not in allowed:
            raise InputError("constraint", str(constraint), f"must bound one of: {', '.join(allowed)}")
    return constraints
