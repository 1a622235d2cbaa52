"""One biology step: division, EPS extraction, the nutrient solve, growth (SPEC 2-4, 6)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from porofilm.scenario import Scenario
from porofilm.sim.kernels import biology as bio_kernels
from porofilm.sim.state import HET, ParticleState


@dataclass(frozen=True)
class BiologyReport:
    """What happened in one biology step."""

    divisions: int
    extractions: int
    nutrient_report: object


class Biology:
    """Applies the biology of one scenario to a particle state and a nutrient field."""

    def __init__(self, scenario: Scenario, nutrient_field, scaffold_cells: np.ndarray | None = None):
        """``scaffold_cells``: bool, grid shape, grid cells whose scaffold counts as biomass for
        the nutrients (a rigid-particle scaffold's, as NUFEB counts its atoms), or None."""
        self.scenario = scenario
        self.field = nutrient_field
        self.box = np.array(scenario.box.lengths, dtype=np.float64)
        self.periodic = np.array(scenario.box.periodic, dtype=np.bool_)
        shape = scenario.grid.shape
        self.het_density = np.zeros(shape)
        self.biomass_present = np.zeros(shape, dtype=np.bool_)
        self.scaffold_cells = scaffold_cells
        self.nutrient_seconds = 0.0

    def deposit(self, state: ParticleState) -> None:
        """Refresh the HET mass density and biomass mask on the nutrient grid."""
        bio_kernels.deposit_biomass(
            state.positions, state.mass, state.species, state.count, self.scenario.grid_spacing_m,
            self.het_density, self.biomass_present,
        )
        if self.scaffold_cells is not None:
            self.biomass_present |= self.scaffold_cells

    def step(self, state: ParticleState, step: int) -> BiologyReport:
        cells = self.scenario.cells
        n_het = int(np.count_nonzero(state.live("species") == HET))
        state.ensure_capacity(state.count + 3 * n_het)
        count, next_ident, divisions, extractions = bio_kernels.divide_and_extract(
            state.positions, state.velocities, state.wall_shear, state.species, state.radius,
            state.outer_radius, state.mass, state.eps_mass, state.ident, state.count, state.next_ident,
            self.scenario.seed, step, self.box, self.periodic, cells.division_diameter_m, cells.eps_ratio,
            cells.het_density_kg_m3, cells.eps_density_kg_m3, self.scenario.integration.nufeb_division,
        )
        state.count = int(count)
        state.next_ident = int(next_ident)
        self.deposit(state)
        started = time.perf_counter()
        report = self.field.update(self.het_density, self.biomass_present)
        self.nutrient_seconds += time.perf_counter() - started
        growth = self.scenario.growth
        bio_kernels.grow(
            state.positions, state.radius, state.outer_radius, state.mass, state.eps_mass, state.species,
            state.count, self.scenario.grid_spacing_m, self.field.substrate, self.field.oxygen,
            growth.mu_max_per_s, growth.ks_substrate_kg_m3, growth.ks_oxygen_kg_m3, growth.yield_het,
            growth.yield_eps, growth.decay_per_s, growth.maintenance_per_s, cells.het_density_kg_m3,
            cells.eps_density_kg_m3, self.scenario.integration.dt_bio_s,
        )
        return BiologyReport(int(divisions), int(extractions), report)
