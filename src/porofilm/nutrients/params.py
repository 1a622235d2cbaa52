"""Frozen, validated settings of the nutrient solvers. SI units."""

from __future__ import annotations

from dataclasses import dataclass

from porofilm.errors import InputError
from porofilm.validation import (
    check_choice,
    check_int_range,
    check_positive,
    check_range,
)

NUTRIENT_MODES = ("nufeb", "steady", "uniform", "linear")


@dataclass(frozen=True)
class NutrientParams:
    """How substrate S and oxygen O are computed each biology step.

    Modes:
      - ``"nufeb"``: NUFEB v1's explicit pseudo-time iteration c <- c + tau (D lap c + R(c)),
        at most ``max_iterations`` sweeps, stopping a nutrient once max |dc/c| < tolerance;
        D x ``biomass_diffusion_factor`` in cells holding biomass; solid does not block.
      - ``"steady"`` (default): D lap c + R(c) = 0 solved to ``steady_relative_residual``
        each biology step; solid cells are zero-flux obstacles when ``solid_blocks``.
      - ``"uniform"``: c = bulk everywhere, fixed.
      - ``"linear"``: fixed profile c(z) = bulk (r + (1 - r) z / Lz), r = ``linear_bottom_ratio``.
    """

    mode: str = "steady"
    diffusion_substrate_m2_s: float = 1.6e-9
    diffusion_oxygen_m2_s: float = 2.3e-9
    bulk_substrate_kg_m3: float = 1e-4
    bulk_oxygen_kg_m3: float = 1e-4
    initial_substrate_kg_m3: float = 1e-4
    initial_oxygen_kg_m3: float = 1e-4
    pseudo_time_step_s: float = 1e-4
    tolerance: float = 5e-6
    max_iterations: int = 100
    biomass_diffusion_factor: float = 0.8
    floor_kg_m3: float = 1e-20
    steady_relative_residual: float = 1e-8
    steady_max_newton_iterations: int = 50
    steady_biomass_diffusion: bool = False
    solid_blocks: bool = True
    linear_bottom_ratio: float = 0.5

    def __post_init__(self) -> None:
        check_choice("nutrients.mode", self.mode, NUTRIENT_MODES)
        check_positive("nutrients.diffusion_substrate_m2_s", self.diffusion_substrate_m2_s, "m^2/s")
        check_positive("nutrients.diffusion_oxygen_m2_s", self.diffusion_oxygen_m2_s, "m^2/s")
        check_positive("nutrients.bulk_substrate_kg_m3", self.bulk_substrate_kg_m3, "kg/m^3")
        check_positive("nutrients.bulk_oxygen_kg_m3", self.bulk_oxygen_kg_m3, "kg/m^3")
        check_positive("nutrients.initial_substrate_kg_m3", self.initial_substrate_kg_m3, "kg/m^3")
        check_positive("nutrients.initial_oxygen_kg_m3", self.initial_oxygen_kg_m3, "kg/m^3")
        check_positive("nutrients.pseudo_time_step_s", self.pseudo_time_step_s, "s")
        check_positive("nutrients.tolerance", self.tolerance)
        check_int_range("nutrients.max_iterations", self.max_iterations, 1, 10**9)
        check_range("nutrients.biomass_diffusion_factor", self.biomass_diffusion_factor, 1e-6, 1.0)
        check_range("nutrients.floor_kg_m3", self.floor_kg_m3, 1e-300, 1e-6, "kg/m^3")
        check_range("nutrients.steady_relative_residual", self.steady_relative_residual, 1e-14, 1e-2)
        check_int_range("nutrients.steady_max_newton_iterations", self.steady_max_newton_iterations, 1, 10000)
        _check_bool("nutrients.steady_biomass_diffusion", self.steady_biomass_diffusion)
        _check_bool("nutrients.solid_blocks", self.solid_blocks)
        check_range("nutrients.linear_bottom_ratio", self.linear_bottom_ratio, 0.0, 1.0)

    @property
    def diffusion_m2_s(self) -> tuple[float, float]:
        """(D_S, D_O) in m^2/s."""
        return (self.diffusion_substrate_m2_s, self.diffusion_oxygen_m2_s)

    @property
    def bulk_kg_m3(self) -> tuple[float, float]:
        """(S_bulk, O_bulk) in kg/m^3."""
        return (self.bulk_substrate_kg_m3, self.bulk_oxygen_kg_m3)


def _check_bool(field: str, value: object) -> None:
    if not isinstance(value, bool):
        raise InputError(field, value, "must be true or false")
