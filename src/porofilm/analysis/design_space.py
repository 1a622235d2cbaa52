"""The design space of each scaffold family and target design regions inside it.

Design variables (Zhai & Yeo 2023; SPEC section 8): ``n_unit``, the integer number of unit
cells per box side, and ``d_bar``, the dimensionless pore or solid size; their ranges and the
target regions are the families' entries in :mod:`porofilm.families`. A *target region* is a rectangle of designs in which the paper
expects good designs; the share of late samples inside it measures how well a study focused.

Uniform expectation rule
------------------------
The paper compares the number of the last 100 samples inside a target region with the number
"a uniform grid" would put there. Its two published values fix the rule: the expectation is
the region's *area share of the continuous design rectangle* times the number of samples,

    expected = count * (n_hi - n_lo) / (N_max - N_min) * (d_hi - d_lo) / (D_max - D_min),

with ``n_unit`` measured as a continuous coordinate on [N_min, N_max] = [1, 15]. For the
sphere family (N in [1, 10], D in [0.9, 1.2] of [0.5, 1.2]) this gives
100 * 9/14 * 0.3/0.7 = 27.55, and for the lattice (N in [1, 10], D in [0.3, 0.5] of
[0.1, 0.5]) 100 * 9/14 * 0.2/0.4 = 32.14, both as published. Counting integer designs
(10 of 15 values) or the seed code's continuous [1, 16) domain before flooring (also 10/15)
would give 28.57 and 33.33 instead, so neither is what the paper used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from porofilm.errors import InputError
from porofilm.families import DESIGN_VARIABLES, family
from porofilm.validation import check_choice


@dataclass(frozen=True)
class DesignBounds:
    """The rectangle of admissible designs: n_unit in [n_min, n_max] (integer), d_bar in
    [d_min, d_max] (dimensionless)."""

    n_min: float
    n_max: float
    d_min: float
    d_max: float

    def __post_init__(self) -> None:
        if not self.n_max > self.n_min:
            raise InputError("bounds.n_max", self.n_max, f"must be > n_min = {self.n_min:g}")
        if not self.d_max > self.d_min:
            raise InputError("bounds.d_max", self.d_max, f"must be > d_min = {self.d_min:g}")

    @property
    def n_span(self) -> float:
        return self.n_max - self.n_min

    @property
    def d_span(self) -> float:
        return self.d_max - self.d_min


def family_bounds(name: str) -> DesignBounds:
    """Design bounds of a registered scaffold family (SPEC section 8)."""
    entry = family(name)
    (n_min, n_max), (d_min, d_max) = entry.n_unit_range, entry.d_bar_range
    return DesignBounds(float(n_min), float(n_max), d_min, d_max)


@dataclass(frozen=True)
class TargetRegion:
    """A rectangle of designs: floor(n_unit) in [n_lo, n_hi] and d_bar in [d_lo, d_hi]
    (both closed intervals)."""

    n_lo: float
    n_hi: float
    d_lo: float
    d_hi: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.n_lo) and np.isfinite(self.n_hi) and self.n_hi > self.n_lo):
            raise InputError("target.n_unit", (self.n_lo, self.n_hi), "must be lo:hi with hi > lo")
        if not (np.isfinite(self.d_lo) and np.isfinite(self.d_hi) and self.d_hi > self.d_lo):
            raise InputError("target.d_bar", (self.d_lo, self.d_hi), "must be lo:hi with hi > lo")

    def contains(self, n_unit: np.ndarray, d_bar: np.ndarray) -> np.ndarray:
        """Boolean mask, shape (n,), of the designs (integer n_unit, d_bar) inside the region."""
        n_unit = np.asarray(n_unit, dtype=float)
        d_bar = np.asarray(d_bar, dtype=float)
        return (
            (n_unit >= self.n_lo) & (n_unit <= self.n_hi) & (d_bar >= self.d_lo) & (d_bar <= self.d_hi)
        )

    def area_share(self, bounds: DesignBounds) -> float:
        """Share of the continuous design rectangle covered by the region (module docstring)."""
        n_width = min(self.n_hi, bounds.n_max) - max(self.n_lo, bounds.n_min)
        d_width = min(self.d_hi, bounds.d_max) - max(self.d_lo, bounds.d_min)
        if n_width <= 0 or d_width <= 0:
            return 0.0
        return (n_width / bounds.n_span) * (d_width / bounds.d_span)

    def as_dict(self) -> dict[str, list[float]]:
        return {"n_unit": [self.n_lo, self.n_hi], "d_bar": [self.d_lo, self.d_hi]}


# The paper's box (SPEC section 8): the default scenario of every family.
PAPER_BOX_M: tuple[float, float, float] = (50e-6, 50e-6, 50e-6)


@dataclass(frozen=True)
class TargetChoice:
    """The target region a study is judged by, or None with ``reason`` saying why there is
    none; ``basis`` says where the region comes from (a sentence)."""

    region: TargetRegion | None
    basis: str


def target_on_box(family: str, box_m: tuple[float, float, float] | None,
                  bounds: DesignBounds | None = None) -> TargetChoice:
    """The family's default target region carried onto a study's box (lengths in m).

    On the paper's box (or with the box unknown) it is the default region itself. On a box
    of the paper's height with another side L_x it keeps the unit-cell pitch a = L_x / N_unit
    and the size ratio D: N_unit scales by L_x / 50 um and the integers inside the scaled
    range form the region. It is None where that leaves fewer than two N_unit values, where
    the height differs (the paper's region has no counterpart there), or where the family
    names no target region."""
    base = default_target(family)
    if base is None:
        return TargetChoice(None, f"the {family} family names no target region")
    bounds = bounds or family_bounds(family)
    if box_m is None:
        return TargetChoice(base, "the paper's target region (the study's box is not recorded; "
                                  "the paper's box is assumed)")
    lx, _, lz = (float(v) for v in box_m)
    px, _, pz = PAPER_BOX_M
    if abs(lz - pz) > 1e-9 * pz:
        return TargetChoice(None, f"the box is {lz * 1e6:g} um high, not the paper's {pz * 1e6:g} um, "
                                  "so the paper's target region has no counterpart on it")
    if abs(lx - px) <= 1e-9 * px:
        return TargetChoice(base, "the paper's target region (the study ran on the paper's box)")
    scale = lx / px
    n_lo = max(int(np.ceil(base.n_lo * scale - 1e-9)), int(bounds.n_min))
    n_hi = min(int(np.floor(base.n_hi * scale + 1e-9)), int(bounds.n_max))
    where = (f"the paper's N_unit {base.n_lo:g}-{base.n_hi:g} on its {px * 1e6:g} um box at the same "
             f"unit-cell pitch on this {lx * 1e6:g} um box (N_unit x {scale:g})")
    if n_hi <= n_lo:
        return TargetChoice(None, f"{where} leaves fewer than two N_unit values, so there is no "
                                  "target region")
    return TargetChoice(TargetRegion(n_lo, n_hi, base.d_lo, base.d_hi), where)


def default_target(name: str) -> TargetRegion | None:
    """The target region of a registered family on the paper's box (SPEC section 9; the
    membrane's: see its entry in :mod:`porofilm.families`), or None where it names none."""
    target = family(name).target
    return None if target is None else TargetRegion(*target)


def parse_target(text: str) -> TargetRegion:
    """Parse ``"n_unit=1:10,d_bar=0.9:1.2"`` into a TargetRegion."""
    spans: dict[str, tuple[float, float]] = {}
    for part in text.split(","):
        name, sep, span = part.strip().partition("=")
        if not sep:
            raise InputError("target", text, "must read n_unit=LO:HI,d_bar=LO:HI")
        check_choice("target variable", name.strip(), DESIGN_VARIABLES)
        lo, colon, hi = span.partition(":")
        try:
            spans[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise InputError(f"target.{name.strip()}", span, "must be LO:HI with two numbers") from None
        if not colon:
            raise InputError(f"target.{name.strip()}", span, "must be LO:HI with two numbers")
    missing = [v for v in DESIGN_VARIABLES if v not in spans]
    if missing:
        raise InputError("target", text, f"must give both n_unit and d_bar (missing {', '.join(missing)})")
    return TargetRegion(*spans["n_unit"], *spans["d_bar"])
