"""The structured operator and its multigrid-preconditioned CG (steady mode's linear solver)."""

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from porofilm.nutrients import NutrientGrid
from porofilm.nutrients.multigrid import (
    Hierarchy,
    Level,
    coarse_level,
    preconditioned_cg,
)
from porofilm.nutrients.steady import StructuredOperator

H = 1e-6


def reference_matrix(fluid, factor):
    """Finite-volume matrix over all cells, written face by face (solid rows left empty)."""
    shape = fluid.shape
    nz = shape[2]
    index = np.arange(fluid.size).reshape(shape)
    rows, cols, vals = [], [], []
    for cell in np.ndindex(shape):
        if not fluid[cell]:
            continue
        row = index[cell]
        diagonal = 0.0
        for axis in range(3):
            for step in (-1, 1):
                other = list(cell)
                other[axis] += step
                if axis < 2:
                    if shape[axis] == 1:
                        continue
                    other[axis] %= shape[axis]
                elif not 0 <= other[axis] < nz:
                    continue
                other = tuple(other)
                if not fluid[other]:
                    continue
                w = 2 * factor[cell] * factor[other] / (factor[cell] + factor[other]) / H**2
                rows.append(row)
                cols.append(index[other])
                vals.append(-w)
                diagonal += w
        if cell[2] == nz - 1:
            diagonal += 2 * factor[cell] / H**2
        rows.append(row)
        cols.append(row)
        vals.append(diagonal)
    return sp.csr_matrix((vals, (rows, cols)), shape=(fluid.size, fluid.size))


def porous(shape, seed, solid_fraction=0.15):
    rng = np.random.default_rng(seed)
    fluid = rng.random(shape) > solid_fraction
    fluid[:, :, -1] = True  # every fluid cell reaches the bulk through the open top layer
    fluid[:, :, -2] = True
    return fluid, 0.3 + rng.random(shape)


@pytest.mark.parametrize("shape", [(7, 10, 9), (2, 5, 6), (1, 3, 4), (5, 1, 3)])
def test_structured_operator_matches_the_assembled_matrix(shape):
    # odd and even periodic lengths, an axis of length 2 (two faces) and of length 1 (none)
    fluid, factor = porous(shape, seed=1)
    op = StructuredOperator(NutrientGrid(shape, H), fluid, factor)
    x = np.where(fluid, np.random.default_rng(2).random(shape), 0.0)
    expected = (reference_matrix(fluid, factor) @ x.ravel()).reshape(shape)
    np.testing.assert_allclose(op.apply(x), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(op.diag, reference_matrix(fluid, factor).diagonal().reshape(shape),
                               rtol=1e-12)


def operator_level(op, sink):
    """L + diag(sink) as a multigrid level (L's row sums are its top-face weights)."""
    absorb = np.where(op.fluid, sink, 0.0)
    return Level(op.wx.copy(), op.wy.copy(), op.wz.copy(), absorb, op.diag + absorb)


def test_cg_solves_a_manufactured_poisson_problem_on_an_odd_periodic_grid_with_obstacles():
    shape = (9, 14, 11)
    fluid, factor = porous(shape, seed=3)
    op = StructuredOperator(NutrientGrid(shape, H), fluid, factor)
    rng = np.random.default_rng(4)
    sink = np.where(rng.random(shape) < 0.2, 50.0 / H**2 * rng.random(shape), 0.0)
    level = operator_level(op, sink)
    exact = np.where(fluid, np.sin(np.arange(fluid.size).reshape(shape) * 0.37) + 2.0, 0.0)
    b = np.empty(shape)
    level.apply(exact, b)
    hierarchy = Hierarchy(level)
    assert len(hierarchy.levels) >= 3
    x = np.empty(shape)
    outcome = preconditioned_cg(hierarchy, b, x, 1e-10, 200)
    r = np.empty(shape)
    level.residual(x, b, r)
    assert np.linalg.norm(r) <= 1e-10 * np.linalg.norm(b)
    assert outcome.relative_residual <= 1e-10
    np.testing.assert_allclose(x, exact, rtol=1e-7, atol=1e-7)
    assert np.all(x[~fluid] == 0.0)
    # a working preconditioner: far fewer iterations than plain CG on the same system
    matrix = reference_matrix(fluid, factor) + sp.diags(sink.ravel())
    keep = fluid.ravel()
    count = []
    spla.cg(matrix[keep][:, keep], b.ravel()[keep], rtol=1e-10, maxiter=2000,
            callback=lambda _: count.append(1))
    assert outcome.iterations < len(count) / 3


def test_vcycle_is_a_symmetric_positive_definite_preconditioner():
    shape = (7, 6, 9)
    fluid, factor = porous(shape, seed=5)
    op = StructuredOperator(NutrientGrid(shape, H), fluid, factor)
    hierarchy = Hierarchy(operator_level(op, 0.0))
    rng = np.random.default_rng(6)
    u = np.where(fluid, rng.standard_normal(shape), 0.0)
    v = np.where(fluid, rng.standard_normal(shape), 0.0)
    mu, mv = np.empty(shape), np.empty(shape)
    hierarchy.vcycle(u, mu)
    hierarchy.vcycle(v, mv)
    assert np.vdot(v, mu) == pytest.approx(np.vdot(u, mv), rel=1e-12)
    assert np.vdot(u, mu) > 0 and np.vdot(v, mv) > 0


def prolong(coarse, fine_shape):
    idx = [np.arange(n) // 2 for n in fine_shape]
    return coarse[np.ix_(*idx)]


def test_galerkin_coarse_operator_is_p_transpose_a_p():
    shape = (7, 5, 6)
    fluid, factor = porous(shape, seed=7, solid_fraction=0.3)
    op = StructuredOperator(NutrientGrid(shape, H), fluid, factor)
    sink = np.where(fluid, 3.0 / H**2, 0.0)
    fine = operator_level(op, sink)
    galerkin = coarse_level(fine, face_factor=1.0)
    rng = np.random.default_rng(8)
    for v in (np.ones(galerkin.shape), rng.standard_normal(galerkin.shape)):
        v = np.where(galerkin.diag != 0, v, 0.0)
        pv = np.where(fluid, prolong(v, shape), 0.0)
        a_pv = np.empty(shape)
        fine.apply(pv, a_pv)
        expected = np.add.reduceat(np.add.reduceat(np.add.reduceat(a_pv, range(0, 7, 2), 0),
                                                   range(0, 5, 2), 1), range(0, 6, 2), 2)
        got = np.empty(galerkin.shape)
        galerkin.apply(v, got)
        np.testing.assert_allclose(got, expected, rtol=1e-11, atol=1e-11 * np.abs(expected).max())
    # row sums (the image of a constant) are the aggregated sinks and top faces for any factor
    halved = coarse_level(fine, face_factor=0.5)
    ones = np.where(halved.diag != 0, 1.0, 0.0)
    row_sums = np.empty(halved.shape)
    halved.apply(ones, row_sums)
    aggregated_sink = np.add.reduceat(np.add.reduceat(np.add.reduceat(sink, range(0, 7, 2), 0),
                                                      range(0, 5, 2), 1), range(0, 6, 2), 2)
    top = np.zeros(halved.shape)
    top[:, :, -1] = 0.5 * np.add.reduceat(np.add.reduceat(op.wz[:, :, -1], range(0, 7, 2), 0),
                                          range(0, 5, 2), 1)
    np.testing.assert_allclose(row_sums, aggregated_sink + top, rtol=1e-11)
    # a coarse cell takes part if any of its fine cells is fluid
    any_fluid = np.add.reduceat(np.add.reduceat(np.add.reduceat(fluid.astype(int), range(0, 7, 2), 0),
                                                range(0, 5, 2), 1), range(0, 6, 2), 2) > 0
    np.testing.assert_array_equal(halved.diag != 0, any_fluid)


def test_threaded_kernels_equal_the_serial_ones_bit_for_bit():
    # one colour's cells are independent, so updating them in parallel cannot race
    from porofilm.nutrients import multigrid_kernels as kern

    shape = (7, 9, 6)
    fluid, factor = porous(shape, seed=9)
    op = StructuredOperator(NutrientGrid(shape, H), fluid, factor)
    rng = np.random.default_rng(10)
    b = np.where(fluid, rng.standard_normal(shape), 0.0)
    x0 = np.where(fluid, rng.standard_normal(shape), 0.0)
    wrap_x, wrap_y = kern._wraps(shape)
    args = (op.wx, op.wy, op.wz, op.diag)
    results = []
    for relax, residual, restrict, prolong_add in (
        (kern.relax_colour_serial, kern.residual_serial, kern.restrict_serial, kern.prolong_add_serial),
        (kern.relax_colour_parallel, kern.residual_parallel, kern.restrict_parallel,
         kern.prolong_add_parallel),
    ):
        x = x0.copy()
        for colour in (0, 1):
            relax(*args, x, b, colour, wrap_x, wrap_y)
        kern.relax_wrap_layers(*args, x, b, wrap_x, wrap_y, True)
        r = np.empty(shape)
        residual(*args, x, b, r)
        coarse = np.empty((4, 5, 3))
        restrict(r, coarse)
        prolong_add(coarse, op.diag, x)
        results.append((x, r, coarse))
    for serial, threaded in zip(*results):
        np.testing.assert_array_equal(serial, threaded)


def test_gauss_seidel_sweeps_reduce_the_error_on_odd_periodic_axes():
    # the third colour keeps the wrapped neighbours of odd periodic axes consistent
    shape = (5, 7, 4)
    fluid = np.ones(shape, bool)
    op = StructuredOperator(NutrientGrid(shape, H), fluid)
    level = operator_level(op, 0.0)
    exact = np.random.default_rng(12).standard_normal(shape)
    b = np.empty(shape)
    level.apply(exact, b)
    x = np.zeros(shape)
    errors = []
    a_e = np.empty(shape)
    for _ in range(30):
        level.smooth(x, b, forward=True)
        level.smooth(x, b, forward=False)
        level.apply(x - exact, a_e)
        errors.append(np.vdot(x - exact, a_e))  # energy norm: symmetric Gauss-Seidel contracts it
    assert errors[-1] < 1e-3 * errors[0]
    assert all(later < earlier for earlier, later in itertools.pairwise(errors))


def test_steady_field_matches_a_direct_newton_solve_on_an_odd_grid_with_pillars():
    # odd, non-cubic periodic grid, solid pillars and the biomass diffusion factor: the whole
    # steady path (structured operator, masked Jacobian, multigrid CG) against sparse LU
    from porofilm.nutrients import NutrientParams, make_nutrient_field
    from porofilm.params import MonodParams

    shape = (5, 7, 9)
    grid = NutrientGrid(shape, H)
    solid = np.zeros(shape, bool)
    solid[1, 2, :6] = solid[3, 5, :6] = solid[4, 0, 2:5] = True
    het = np.zeros(shape)
    het[:, :, :4] = 20.0 * np.random.default_rng(13).random((5, 7, 4))
    het[solid] = 0.0
    monod = MonodParams()
    params = NutrientParams(steady_biomass_diffusion=True, bulk_oxygen_kg_m3=1e-2, initial_oxygen_kg_m3=1e-2)
    field = make_nutrient_field(params, grid, monod, solid)
    report = field.update(het, het > 0)
    assert report.converged and report.residual < 1e-8
    assert field.oxygen[~solid].min() > 0.9e-2  # Ks_O = 0: substrate uptake is mu X / Y everywhere
    fluid = ~solid
    keep = fluid.ravel()
    factor = np.where(het > 0, params.biomass_diffusion_factor, 1.0)
    d = params.diffusion_substrate_m2_s
    bulk = params.bulk_substrate_kg_m3
    matrix = (d * reference_matrix(fluid, factor))[keep][:, keep].tocsc()
    supply = np.zeros(shape)
    supply[:, :, -1] = d * bulk * 2 * factor[:, :, -1] / H**2
    supply = supply.ravel()[keep]
    k = (monod.mu_max_per_s * monod.substrate_per_growth * het).ravel()[keep]
    ks = monod.ks_substrate_kg_m3
    s = np.full(keep.sum(), bulk)
    for _ in range(30):
        gap = matrix @ s - supply + k * s / (ks + s)
        if np.linalg.norm(gap) < 1e-13 * np.linalg.norm(supply):
            break
        s -= spla.spsolve(matrix + sp.diags(k * ks / (ks + s) ** 2), gap)
    assert s.min() > 0.1 * bulk and s.min() < 0.7 * bulk  # wet everywhere, but far from bulk
    np.testing.assert_allclose(field.substrate[fluid], s, rtol=1e-6)
    assert abs(report.substrate_imbalance) < 1e-6


def test_a_closed_pore_without_sink_leaves_a_consistent_singular_system_solvable():
    # the pore's block is singular (constants); a right-hand side with no net source in it
    # is consistent, and CG with the V-cycle (pseudo-inverse on the coarsest level) solves it
    shape = (8, 8, 12)
    fluid = np.ones(shape, bool)
    fluid[:, :, 5] = False  # a sealed floor: the cells below it form a closed pore
    op = StructuredOperator(NutrientGrid(shape, H), fluid)
    level = operator_level(op, 0.0)
    rng = np.random.default_rng(14)
    exact = np.where(fluid, rng.standard_normal(shape), 0.0)
    exact[:, :, :5] -= exact[:, :, :5].mean()  # the pore part orthogonal to its null space
    b = np.empty(shape)
    level.apply(exact, b)
    hierarchy = Hierarchy(level, coarsest_cells=8 * 8 * 12)  # the singular system on one level
    assert hierarchy.coarsest.factor is None
    x = np.empty(shape)
    outcome = preconditioned_cg(Hierarchy(level), b, x, 1e-10, 200)
    assert outcome.relative_residual <= 1e-10
    np.testing.assert_allclose(x[:, :, 6:], exact[:, :, 6:], rtol=1e-6, atol=1e-6)
    pore = x[:, :, :5] - x[:, :, :5].mean()  # determined up to a constant
    np.testing.assert_allclose(pore, exact[:, :, :5], atol=1e-6)
    direct = np.empty(shape)
    hierarchy.vcycle(b, direct)  # one level: the pseudo-inverse itself
    np.testing.assert_allclose(direct[:, :, 6:], exact[:, :, 6:], atol=1e-8)
