"""The scaffold families of the design study, one registry entry each (SPEC section 8).

A family is a scaffold built from a design (``n_unit``, ``d_bar``): ``n_unit`` unit cells per
box side and ``d_bar``, the dimensionless size D whose meaning and range are the family's. Its
entry names the class that builds it, the signed-distance kernel code its scaffolds are
evaluated under, its N and D ranges, the scenario its studies start from by default and the
target region a report judges its studies by. Scenario validation, the objective, the design
spaces, the analysis, the command-line help and the scaffold classes all read these entries;
nothing else lists the families.

Adding a family: write its scaffold class (a frozen :class:`porofilm.geometry.Scaffold` built as
``cls(n_unit, d_bar, box_m=..., material_z_m=...)``) and call :func:`register_family` once. A
class whose signed distance is sampled on a grid (kernel code :data:`CODE_GRID`, e.g. through
:class:`porofilm.geometry.VoxelScaffold`) needs nothing else; an exact analytic distance adds
its numba function and code to the dispatch of :mod:`porofilm.geometry.kernels`.

This module imports no numba, torch or matplotlib: ``porofilm --help`` reads it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from importlib import import_module

from porofilm.errors import InputError
from porofilm.validation import check_choice, check_int_range, check_range

CODE_NONE = 0
CODE_MEMBRANE = 1
CODE_LATTICE = 2
CODE_SPHERES = 3
CODE_GRID = 4
KERNEL_CODES = (CODE_MEMBRANE, CODE_LATTICE, CODE_SPHERES, CODE_GRID)
"""Signed-distance kernel codes of :mod:`porofilm.geometry.kernels` (0: no scaffold): the
three analytic families and SDF samples on a grid."""

DESIGN_VARIABLES: tuple[str, ...] = ("n_unit", "d_bar")
"""The two variables of every family's design."""


@dataclass(frozen=True)
class ScaffoldFamily:
    """One scaffold family.

    name: how scenarios, studies and the command line call it ("membrane").
    scaffold_class: the class, or ``"module:Class"`` imported on first use (the built-in
        families', so that reading the registry loads no numba).
    kernel_code: the :mod:`porofilm.geometry.kernels` code of its signed distance.
    d_bar_range: (low, high) of D, dimensionless; d_bar_meaning: what D is, in words.
    default_scenario: named scenario or TOML file its studies run on unless told otherwise.
    n_unit_range: (low, high), integers, unit cells per box side.
    target: (n_lo, n_hi, d_lo, d_hi), the design rectangle where good designs are expected
        on the paper's box, or None for none.
    """

    name: str
    scaffold_class: type | str
    kernel_code: int
    d_bar_range: tuple[float, float]
    d_bar_meaning: str
    default_scenario: str
    n_unit_range: tuple[int, int] = (1, 15)
    target: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or not self.name.replace("-", "_").isidentifier():
            raise InputError("family.name", self.name, "must be a non-empty name of letters, digits, - and _")
        if self.name in RESERVED_NAMES:
            raise InputError("family.name", self.name, f"must not be one of {', '.join(RESERVED_NAMES)}")
        if self.kernel_code not in KERNEL_CODES:
            raise InputError(f"{self.name}.kernel_code", self.kernel_code, f"must be one of {KERNEL_CODES}")
        n_low, n_high = (check_int_range(f"{self.name}.n_unit_range", n, 1, 10_000) for n in self.n_unit_range)
        d_low, d_high = (float(d) for d in self.d_bar_range)
        if not (math.isfinite(d_low) and math.isfinite(d_high) and 0.0 < d_low < d_high):
            raise InputError(f"{self.name}.d_bar_range", self.d_bar_range, "must be (low, high) with 0 < low < high")
        if n_high < n_low:
            raise InputError(f"{self.name}.n_unit_range", self.n_unit_range, "must be (low, high) with low <= high")
        object.__setattr__(self, "n_unit_range", (n_low, n_high))
        object.__setattr__(self, "d_bar_range", (d_low, d_high))

    def check_design(self, n_unit, d_bar) -> tuple[int, float]:
        """(n_unit, d_bar) as int and float; InputError naming the variable when outside the ranges."""
        if isinstance(n_unit, numbers.Integral) and not isinstance(n_unit, bool):
            n_unit = int(n_unit)  # NumPy integers too
        n_unit = check_int_range("n_unit", n_unit, *self.n_unit_range)
        return n_unit, check_range("d_bar", d_bar, *self.d_bar_range)

    def load_class(self) -> type:
        """The scaffold class (imported now when given as ``"module:Class"``)."""
        if isinstance(self.scaffold_class, str):
            module, _, name = self.scaffold_class.partition(":")
            return getattr(import_module(module), name)
        return self.scaffold_class

    def build(self, n_unit: int, d_bar: float, *, box_m, material_z_m):
        """The family's scaffold of this design in a box ``box_m`` (3 lengths, m) with the
        material region ``material_z_m`` ((z0, z1), m)."""
        n_unit, d_bar = self.check_design(n_unit, d_bar)
        return self.load_class()(n_unit, d_bar, box_m=tuple(box_m), material_z_m=tuple(material_z_m))


RESERVED_NAMES = ("none", "file", "unconfined")
"""Scaffold names that are not families: no scaffold, a scaffold file, the unconfined runs."""

_REGISTRY: dict[str, ScaffoldFamily] = {}


def register_family(entry: ScaffoldFamily) -> ScaffoldFamily:
    """Add ``entry`` to the registry; registering the same entry again does nothing, another
    entry under a registered name is refused."""
    known = _REGISTRY.get(entry.name)
    if known is not None and known != entry:
        raise InputError("family.name", entry.name, "is already registered to another family")
    _REGISTRY[entry.name] = entry
    return entry


def family_names() -> tuple[str, ...]:
    """The registered families' names, in registration order."""
    return tuple(_REGISTRY)


def is_family(name: object) -> bool:
    return isinstance(name, str) and name in _REGISTRY


def family(name: str) -> ScaffoldFamily:
    """The registered family called ``name``; InputError naming the choices otherwise."""
    check_choice("family", name, family_names())
    return _REGISTRY[name]


def n_unit_help() -> str:
    """The command line's words for --n-unit."""
    ranges = sorted({f"{e.n_unit_range[0]}..{e.n_unit_range[1]}" for e in _REGISTRY.values()})
    return f"unit cells per box side, {' or '.join(ranges)}"


def d_bar_help() -> str:
    """The command line's words for --d-bar: each family's D, its meaning and range."""
    parts = [f"{e.name} {e.d_bar_range[0]:g}..{e.d_bar_range[1]:g} ({e.d_bar_meaning})" for e in _REGISTRY.values()]
    return "the family's normalized size D: " + ", ".join(parts)


register_family(ScaffoldFamily(
    name="membrane", scaffold_class="porofilm.geometry.families:Membrane", kernel_code=CODE_MEMBRANE,
    d_bar_range=(0.1, 0.9), d_bar_meaning="hole diameter / unit cell", default_scenario="membrane",
    # the paper puts its optimum at N 10-11 with the narrowest pores (D = 0.1) but names no target
    # region; this one spans N 8-13 around it and the narrowest quarter of the D range
    target=(8, 13, 0.1, 0.3),
))
register_family(ScaffoldFamily(
    name="lattice", scaffold_class="porofilm.geometry.families:Lattice", kernel_code=CODE_LATTICE,
    d_bar_range=(0.1, 0.5), d_bar_meaning="channel width / unit cell", default_scenario="lattice",
    target=(1, 10, 0.3, 0.5),  # SPEC section 9
))
register_family(ScaffoldFamily(
    name="spheres", scaffold_class="porofilm.geometry.families:Spherepacking", kernel_code=CODE_SPHERES,
    d_bar_range=(0.5, 1.2), d_bar_meaning="sphere diameter / unit cell", default_scenario="spheres",
    target=(1, 10, 0.9, 1.2),  # SPEC section 9
))
