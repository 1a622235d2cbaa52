"""Steady mode against analytic one-dimensional solutions and mass conservation."""

import numpy as np
import pytest

from porofilm.nutrients import NutrientGrid, NutrientParams, make_nutrient_field
from porofilm.params import MonodParams

LZ = 50e-6
D_S = 1.6e-9
BULK = 1e-4


def column(nz, nxy=2):
    return NutrientGrid((nxy, nxy, nz), LZ / nz)


def centres(grid):
    return (np.arange(grid.shape[2]) + 0.5) * grid.spacing_m


def test_pure_diffusion_is_constant_at_bulk():
    grid = column(16)
    field = make_nutrient_field(NutrientParams(initial_substrate_kg_m3=3e-5), grid, MonodParams())
    report = field.update(np.zeros(grid.shape), np.zeros(grid.shape, bool))
    assert report.converged
    np.testing.assert_allclose(field.substrate, BULK, rtol=1e-7)
    np.testing.assert_allclose(field.oxygen, BULK, rtol=1e-7)


def test_sink_at_bottom_gives_linear_profile():
    # zero-order uptake q (kg/m^3/s) in the bottom layer only: flux q h through every plane above,
    # c(z) = bulk - q h (Lz - z) / D, which finite volumes reproduce exactly
    grid = column(20)
    monod = MonodParams(ks_substrate_kg_m3=0.0)
    x = np.zeros(grid.shape)
    x[:, :, 0] = 1.0
    q = monod.mu_max_per_s * monod.substrate_per_growth * 1.0
    field = make_nutrient_field(NutrientParams(), grid, monod)
    field.update(x, x > 0)
    z = centres(grid)[1:]
    expected = BULK - q * grid.spacing_m * (LZ - z) / D_S
    assert expected.min() > 0.5 * BULK
    np.testing.assert_allclose(field.substrate[0, 0, 1:], expected, rtol=1e-7)


def _first_order_error(nz):
    # R = -(mu/Y) X S/(Ks+S) with Ks >> S: first order with rate kappa = mu X / (Y Ks)
    grid = column(nz)
    monod = MonodParams(ks_substrate_kg_m3=1.0)
    decay_length = LZ / 2.0
    kappa = D_S / decay_length**2
    x_density = kappa * monod.yield_het * monod.ks_substrate_kg_m3 / monod.mu_max_per_s
    x = np.full(grid.shape, x_density)
    field = make_nutrient_field(NutrientParams(), grid, monod)
    report = field.update(x, x > 0)
    assert report.converged
    z = centres(grid)
    expected = BULK * np.cosh(z / decay_length) / np.cosh(LZ / decay_length)
    return np.abs(field.substrate[0, 0] / expected - 1).max(), report


def test_first_order_consumption_matches_cosh_profile_with_second_order_error():
    coarse, _ = _first_order_error(20)
    fine, report = _first_order_error(40)
    assert fine < 2e-3
    assert 3.0 < coarse / fine < 5.0  # second-order finite volumes
    assert abs(report.substrate_imbalance) < 1e-6


def test_zero_order_consumption_leaves_a_dry_zone():
    nz = 50
    grid = column(nz)
    monod = MonodParams(ks_substrate_kg_m3=0.0)
    wet_depth = 0.5 * LZ
    q = 2 * D_S * BULK / wet_depth**2  # c = q/(2D) (z - z_d)^2 above z_d = Lz - wet_depth
    x = np.full(grid.shape, q * monod.yield_het / monod.mu_max_per_s)
    field = make_nutrient_field(NutrientParams(), grid, monod)
    report = field.update(x, x > 0)
    assert report.converged
    s = field.substrate[0, 0]
    z = centres(grid)
    front = LZ - wet_depth
    expected = np.where(z > front, q / (2 * D_S) * (z - front) ** 2, 0.0)
    assert s.min() >= 0.0
    assert np.all(s[z < front - 2 * grid.spacing_m] < 1e-9 * BULK)
    assert np.abs(s - expected).max() < 0.02 * BULK
    assert abs(report.substrate_imbalance) < 1e-6
    # consumption equals the analytic flux q * wet depth per unit area to discretisation error
    area = grid.box_lengths_m[0] * grid.box_lengths_m[1]
    assert report.substrate_consumption_kg_s == pytest.approx(q * wet_depth * area, rel=0.03)


def test_oxygen_dry_zone_stops_substrate_uptake():
    grid = column(40)
    monod = MonodParams(ks_oxygen_kg_m3=0.0)
    params = NutrientParams(bulk_oxygen_kg_m3=2e-6, initial_oxygen_kg_m3=2e-6)
    x = np.full(grid.shape, 5.0)
    field = make_nutrient_field(params, grid, monod)
    report = field.update(x, x > 0)
    assert report.converged
    o = field.oxygen[0, 0]
    s = field.substrate[0, 0]
    dry = o < 1e-9 * params.bulk_oxygen_kg_m3
    assert dry.any() and not dry.all() and o.min() >= 0.0
    # below the oxygen front nothing is consumed, so substrate is flat there (zero flux bottom)
    np.testing.assert_allclose(s[dry], s[dry][0], rtol=1e-6)
    assert s.min() >= 0
    assert abs(report.substrate_imbalance) < 1e-6
    assert abs(report.oxygen_imbalance) < 1e-6


def membrane(grid, hole):
    solid = np.zeros(grid.shape, bool)
    nz = grid.shape[2]
    solid[:, :, nz // 2 - 2 : nz // 2 + 2] = True
    if hole:
        solid[1:3, 1:3, nz // 2 - 2 : nz // 2 + 2] = False
    return solid


def test_solid_obstacle_is_zero_flux_and_conserves_mass():
    grid = NutrientGrid((6, 6, 16), 50e-6 / 16)
    x = np.zeros(grid.shape)
    x[:, :, :3] = 20.0
    results = {}
    for hole in (True, False):
        solid = membrane(grid, hole)
        field = make_nutrient_field(NutrientParams(), grid, MonodParams(), solid)
        report = field.update(x, x > 0)
        assert report.converged
        assert field.substrate.min() >= 0
        results[hole] = (field, report)
    open_report = results[True][1]
    assert abs(open_report.substrate_imbalance) < 1e-6
    assert abs(open_report.oxygen_imbalance) < 1e-6
    sealed_field, sealed = results[False]
    # nothing crosses a closed slab: the consumers below starve
    assert sealed.substrate_flux_in_kg_s < 1e-6 * results[True][1].substrate_flux_in_kg_s
    assert sealed_field.substrate[:, :, :3].max() < 1e-3 * BULK
    # solid that does not block (NUFEB's behaviour) feeds the bottom as if it were absent
    open_field = make_nutrient_field(NutrientParams(solid_blocks=False), grid, MonodParams(),
                                     membrane(grid, False))
    no_solid = make_nutrient_field(NutrientParams(), grid, MonodParams())
    open_field.update(x, x > 0)
    no_solid.update(x, x > 0)
    np.testing.assert_allclose(open_field.substrate, no_solid.substrate, rtol=1e-6)
    assert results[True][1].substrate_consumption_kg_s < no_solid.update(x, x > 0).substrate_consumption_kg_s


def test_warm_start_needs_no_newton_step_and_tracks_changes():
    grid = NutrientGrid((8, 8, 12), 50e-6 / 12)
    rng = np.random.default_rng(3)
    x = np.zeros(grid.shape)
    x[:, :, :4] = 40 * rng.random((8, 8, 4))
    field = make_nutrient_field(NutrientParams(), grid, MonodParams())
    first = field.update(x, x > 0)
    again = field.update(x, x > 0)
    assert first.iterations > 0 and again.iterations == 0
    grown = field.update(1.2 * x, x > 0)
    assert grown.converged and grown.residual < 1e-8 and grown.iterations > 0
    assert grown.mean_substrate < first.mean_substrate
