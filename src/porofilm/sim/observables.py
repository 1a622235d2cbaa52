"""Observables recorded during a run: population and nutrient rows, z-profiles.

Each is computed from what it names: the particles, the nutrient field, the scenario and the
last biology step's report; :mod:`porofilm.observe` writes the rows.
"""

from __future__ import annotations

import numpy as np

from porofilm.scenario import Scenario
from porofilm.sim.biology import BiologyReport
from porofilm.sim.state import EPS, HET, ParticleState

TIMESERIES_COLUMNS = (
    "step", "time_s", "n_het", "n_eps", "n_total", "mass_het", "mass_eps", "mass_shell",
    "mean_s", "mean_o2", "n_objective", "max_z_m", "divisions", "extractions",
    "nutrient_iterations", "nutrient_converged", "substrate_flux_in_kg_s",
    "substrate_consumption_kg_s", "oxygen_flux_in_kg_s", "oxygen_consumption_kg_s",
)

PROFILE_COLUMNS = ("step", "z_lo_m", "z_hi_m", "n_het", "n_eps", "n_total")


def population_row(
    state: ParticleState, field, scenario: Scenario, step: int, biology: BiologyReport | None
) -> dict:
    """One time-series row at ``step`` (masses in kg, concentrations in kg/m^3, fluxes in kg/s);
    ``field``: the nutrient field; ``biology``: the last biology step's report (None before it)."""
    species = state.live("species")
    mass = state.live("mass")
    z = state.live("positions")[:, 2]
    het = species == HET
    low, high = scenario.regions.objective_z_m
    report = biology.nutrient_report if biology is not None else None
    return {
        "step": step,
        "time_s": step * scenario.integration.dt_s,
        "n_het": int(het.sum()),
        "n_eps": int((species == EPS).sum()),
        "n_total": int(state.count),
        "mass_het": float(mass[het].sum()),
        "mass_eps": float(mass[~het].sum()),
        "mass_shell": float(state.live("eps_mass")[het].sum()),
        "mean_s": float(getattr(report, "mean_substrate", np.mean(field.substrate))),
        "mean_o2": float(getattr(report, "mean_oxygen", np.mean(field.oxygen))),
        "n_objective": int(np.count_nonzero((z >= low) & (z <= high))),
        "max_z_m": float(z.max(initial=0.0)),
        "divisions": biology.divisions if biology is not None else 0,
        "extractions": biology.extractions if biology is not None else 0,
        "nutrient_iterations": int(getattr(report, "iterations", 0)),
        "nutrient_converged": bool(getattr(report, "converged", True)),
        "substrate_flux_in_kg_s": float(getattr(report, "substrate_flux_in_kg_s", 0.0)),
        "substrate_consumption_kg_s": float(getattr(report, "substrate_consumption_kg_s", 0.0)),
        "oxygen_flux_in_kg_s": float(getattr(report, "oxygen_flux_in_kg_s", 0.0)),
        "oxygen_consumption_kg_s": float(getattr(report, "oxygen_consumption_kg_s", 0.0)),
    }


def z_profile(positions: np.ndarray, species: np.ndarray, height_m: float, slices: int):
    """Counts of HET and EPS centres in ``slices`` equal slices of [0, height_m].

    Returns (edges (slices+1,) m, het (slices,), eps (slices,)).
    """
    edges = np.linspace(0.0, height_m, slices + 1)
    het, _ = np.histogram(positions[species == HET, 2], bins=edges)
    eps, _ = np.histogram(positions[species == EPS, 2], bins=edges)
    return edges, het, eps


def profile_rows(state: ParticleState, scenario: Scenario, step: int) -> list[dict]:
    """The z-profile at ``step`` as table rows (the scenario's box height and slice count)."""
    edges, het, eps = z_profile(
        state.live("positions"), state.live("species"), scenario.box.lz_m, scenario.output.profile_slices,
    )
    return [
        {"step": step, "z_lo_m": float(edges[k]), "z_hi_m": float(edges[k + 1]), "n_het": int(het[k]),
         "n_eps": int(eps[k]), "n_total": int(het[k] + eps[k])}
        for k in range(len(het))
    ]
