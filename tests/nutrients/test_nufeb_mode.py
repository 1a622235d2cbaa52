"""NUFEB mode against a plain re-implementation of its pseudo-time iteration."""

import numpy as np
import pytest

from porofilm.errors import InputError
from porofilm.nutrients import NutrientGrid, NutrientParams, make_nutrient_field
from porofilm.params import MonodParams


def reference_iteration(s, o, ghosts, het, present, grid, params, monod, sweeps):
    """Written cell by cell from SPEC section 7 and NUFEB's fix kinetics/diffusion."""
    nx, ny, nz = grid.shape
    h = grid.spacing_m
    conc = [s.copy(), o.copy()]
    pad = [ghosts[0].copy(), ghosts[1].copy()]
    diff = (params.diffusion_substrate_m2_s, params.diffusion_oxygen_m2_s)
    bulk = params.bulk_kg_m3
    for _ in range(sweeps):
        reaction = [np.zeros(grid.shape), np.zeros(grid.shape)]
        for i, j, k in np.ndindex(grid.shape):
            x = het[i, j, k]
            if x == 0:
                continue
            sv, ov = conc[0][i, j, k], conc[1][i, j, k]
            r1 = monod.mu_max_per_s * (sv / (monod.ks_substrate_kg_m3 + sv)) * (ov / (monod.ks_oxygen_kg_m3 + ov))
            reaction[0][i, j, k] = -(1 / monod.yield_het) * (r1 * x)
            reaction[1][i, j, k] = -((1 - monod.yield_het - monod.yield_eps) / monod.yield_het) * r1 * x
        for n in range(2):
            p = pad[n]
            p[1:-1, 1:-1, 1:-1] = conc[n]
            new = np.empty(grid.shape)
            for i, j, k in np.ndindex(grid.shape):
                d = diff[n] * (params.biomass_diffusion_factor if present[i, j, k] else 1.0)
                c = p[i + 1, j + 1, k + 1]
                jx = (d * (p[i + 2, j + 1, k + 1] - c) / h - d * (c - p[i, j + 1, k + 1]) / h) / h
                jy = (d * (p[i + 1, j + 2, k + 1] - c) / h - d * (c - p[i + 1, j, k + 1]) / h) / h
                jz = (d * (p[i + 1, j + 1, k + 2] - c) / h - d * (c - p[i + 1, j + 1, k]) / h) / h
                v = c + (jx + jy + jz + reaction[n][i, j, k]) * params.pseudo_time_step_s
                new[i, j, k] = v if v > 0 else params.floor_kg_m3
            conc[n] = new
            inner = p[1:-1, 1:-1, 1:-1].copy()  # ghosts lag: taken from the previous sweep
            p[0, 1:-1, 1:-1] = inner[-1]
            p[-1, 1:-1, 1:-1] = inner[0]
            p[1:-1, 0, 1:-1] = inner[:, -1]
            p[1:-1, -1, 1:-1] = inner[:, 0]
            p[1:-1, 1:-1, 0] = inner[:, :, 0]
            p[1:-1, 1:-1, -1] = 2 * bulk[n] - inner[:, :, -1]
    return conc, pad


@pytest.fixture
def small_case():
    grid = NutrientGrid((3, 4, 5), 2.0e-6)
    rng = np.random.default_rng(7)
    het = np.where(rng.random(grid.shape) < 0.5, 80.0 * rng.random(grid.shape), 0.0)
    present = (het > 0) | (rng.random(grid.shape) < 0.2)
    return grid, het, present


def test_reproduces_hand_iteration_to_round_off_across_two_steps(small_case):
    grid, het, present = small_case
    monod = MonodParams()
    params = NutrientParams(mode="nufeb", max_iterations=7, tolerance=1e-30,
                            initial_substrate_kg_m3=6e-5, bulk_oxygen_kg_m3=2e-4)
    field = make_nutrient_field(params, grid, monod)
    ghosts = field.state()["ghosts"]
    s, o = field.substrate.copy(), field.oxygen.copy()
    for step in range(2):
        report = field.update(het, present)
        (s, o), ghosts = reference_iteration(s, o, ghosts, het, present, grid, params, monod, 7)
        assert report.iterations == 7 and not report.converged
        np.testing.assert_allclose(field.substrate, s, rtol=1e-13, atol=0)
        np.testing.assert_allclose(field.oxygen, o, rtol=1e-13, atol=0)
        np.testing.assert_allclose(field.state()["ghosts"][:, 1:-1, 1:-1, [0, -1]],
                                   np.stack(ghosts)[:, 1:-1, 1:-1, [0, -1]], rtol=1e-13)


def test_explicit_stability_limit_is_enforced():
    grid = NutrientGrid((4, 4, 4), 50e-6 / 64)  # h^2/(6 D_O) = 4.4e-5 s < tau = 1e-4 s
    with pytest.raises(InputError, match="nutrients.pseudo_time_step_s"):
        make_nutrient_field(NutrientParams(mode="nufeb"), grid, MonodParams())


def test_floor_replaces_non_positive_values(small_case):
    grid, het, present = small_case
    params = NutrientParams(mode="nufeb", max_iterations=3, tolerance=1e-30,
                            initial_substrate_kg_m3=1e-9)
    field = make_nutrient_field(params, grid, MonodParams(ks_substrate_kg_m3=0.0))
    field.update(het, present)
    assert field.substrate.min() == params.floor_kg_m3


def test_converges_to_the_steady_solution_with_enough_sweeps():
    grid = NutrientGrid((3, 3, 8), 5e-6)
    het = np.zeros(grid.shape)
    het[:, :, :3] = 5.0
    present = het > 0
    monod = MonodParams()
    nufeb = make_nutrient_field(NutrientParams(mode="nufeb", max_iterations=400000, tolerance=1e-12,
                                               biomass_diffusion_factor=1.0), grid, monod)
    steady = make_nutrient_field(NutrientParams(), grid, monod)
    report = nufeb.update(het, present)
    steady.update(het, present)
    assert report.converged
    np.testing.assert_allclose(nufeb.substrate, steady.substrate, rtol=1e-4)
    np.testing.assert_allclose(nufeb.oxygen, steady.oxygen, rtol=1e-4)
    assert abs(report.substrate_imbalance) < 1e-3


def test_seed_setting_barely_moves_the_field(small_case):
    # 100 sweeps of 1e-4 s advance 0.01 s of diffusion: far from the steady state
    grid = NutrientGrid((5, 5, 30), 50e-6 / 30)
    het = np.zeros(grid.shape)
    het[:, :, :5] = 50.0
    field = make_nutrient_field(NutrientParams(mode="nufeb"), grid, MonodParams())
    report = field.update(het, het > 0)
    assert report.iterations == 100 and not report.converged
    assert report.substrate_consumption_kg_s > 10 * report.substrate_flux_in_kg_s
