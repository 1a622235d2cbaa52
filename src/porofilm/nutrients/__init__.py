"""Substrate and oxygen diffusion-reaction on a grid over the box (SPEC sections 2 and 7)."""

from porofilm.nutrients.field import (
    FixedNutrientField,
    NufebNutrientField,
    NutrientField,
    NutrientReport,
    SteadyNutrientField,
    make_nutrient_field,
)
from porofilm.nutrients.grid import NutrientGrid
from porofilm.nutrients.params import NUTRIENT_MODES, NutrientParams

__all__ = [
    "NUTRIENT_MODES",
    "FixedNutrientField",
    "NufebNutrientField",
    "NutrientField",
    "NutrientGrid",
    "NutrientParams",
    "NutrientReport",
    "SteadyNutrientField",
    "make_nutrient_field",
]
