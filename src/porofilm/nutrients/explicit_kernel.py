"""Numba kernel of NUFEB v1's explicit pseudo-time iteration (SPEC section 7, NUFEB mode).

Arrays: ``conc`` (2, nx, ny, nz) holds S and O in the cells; ``padded`` (2, nx+2, ny+2, nz+2)
holds, per nutrient, the ghost layer of the previous sweep (its inner part is scratch).
One sweep of a nutrient that has not yet converged:

  prev   = current cells, with the ghosts left by the previous sweep
  c_new  = prev + tau (D_cell lap7(prev) + R(prev)),  c_new <= 0 replaced by the floor
  ghosts = from prev: periodic images in x and y, mirror at z = 0, 2 bulk - c at the top

so the ghosts lag the cells by one sweep, as in NUFEB's single-process run. R is evaluated
from the current iterate at the start of each sweep for every nutrient; D_cell is the
diffusion coefficient of the cell itself, used for all six of its faces. A nutrient stops
being updated once max |c_new - prev| / prev < tol over all cells (tested as
|c_new - prev| - tol prev < 0, without a division); the iteration ends when every nutrient has
stopped or after ``max_iterations`` sweeps.

Implementation: each nutrient has two padded buffers, separate arrays; a sweep reads one and
writes the other's cells, then the other's ghosts from the first's cells, and they swap, so no
sweep copies the cells. One pass updates both nutrients, the reaction computed in the same pass
from the current iterate; once a nutrient has stopped, the pass still computes it, into its
spare buffer, which is then left alone (a pass of one nutrient alone would cost about as much,
and its values differed from a pass of both in the last bit, LLVM ordering the sums of its
reassociable arithmetic differently). The convergence test counts the cells that have not
converged (an integer sum), the stencil uses tau D_cell / h^2 precomputed per cell, and the two
Monod saturations share one division. The kernels use numpy's error model: under Python's,
every division tests for zero to raise, a branch that kept LLVM from vectorizing the loop over
z (the denominators here are sums of positive constants and concentrations). Grids of at least
``THREADED_MIN_CELLS`` cells split the rows of x among threads (the result does not depend on
how many).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


_VECTOR_MATH = {"contract", "nnan", "ninf", "nsz", "reassoc"}


@njit(cache=True, inline="always", fastmath=_VECTOR_MATH)
def _stencil(now, coefficient, rate, i, j, k, floor):
    """New value of cell (i, j, k) of the padded buffer ``now``: the 7-point update, values
    <= 0 replaced by ``floor``."""
    centre = now[i, j, k]
    neighbours = (now[i - 1, j, k] + now[i + 1, j, k]) + (now[i, j - 1, k] + now[i, j + 1, k]) + (
        now[i, j, k - 1] + now[i, j, k + 1]
    )
    value = centre + coefficient * (neighbours - 6.0 * centre) + rate
    return value if value > 0.0 else floor


@njit(cache=True, inline="always", fastmath=_VECTOR_MATH, error_model="numpy")
def _growth_and_oxygen_term(s, o, ks_s, ks_o, mu_max):
    """Monod growth rate mu_max s/(ks_s + s) o/(ks_o + o) (1/s) and o/(ks_o + o), over one
    shared division."""
    substrate_denominator = ks_s + s
    oxygen_denominator = ks_o + o
    shared = 1.0 / (substrate_denominator * oxygen_denominator)
    oxygen_term = o * substrate_denominator * shared
    return mu_max * (s * oxygen_denominator * shared) * oxygen_term, oxygen_term


@njit(cache=True, inline="always", fastmath=_VECTOR_MATH)
def _unconverged(value, previous, tol):
    """1 where |value - previous| / previous >= tol (previous > 0), else 0."""
    return 0 if abs(value - previous) - tol * previous < 0.0 else 1


@njit(cache=True, inline="always", fastmath=_VECTOR_MATH, error_model="numpy")
def _row(i, s_now, o_now, s_next, o_next, s_coefficients, o_coefficients, het_density, constants):
    """Row i of a sweep of both nutrients; returns the numbers of its cells (S, O) that have
    not converged."""
    tau, floor, tol, mu_max, ks_s, ks_o, substrate_per_growth, oxygen_per_growth, maintenance = constants
    ny, nz = het_density.shape[1], het_density.shape[2]
    unconverged_s = 0
    unconverged_o = 0
    for j in range(ny):
        for k in range(nz):
            x = het_density[i, j, k]
            s = s_now[i + 1, j + 1, k + 1]
            o = o_now[i + 1, j + 1, k + 1]
            growth, oxygen_term = _growth_and_oxygen_term(s, o, ks_s, ks_o, mu_max)
            substrate_rate = -substrate_per_growth * (growth * x) * tau
            oxygen_rate = (-oxygen_per_growth * growth * x - maintenance * oxygen_term * x) * tau
            new_s = _stencil(s_now, s_coefficients[i, j, k], substrate_rate, i + 1, j + 1, k + 1, floor)
            new_o = _stencil(o_now, o_coefficients[i, j, k], oxygen_rate, i + 1, j + 1, k + 1, floor)
            s_next[i + 1, j + 1, k + 1] = new_s
            o_next[i + 1, j + 1, k + 1] = new_o
            unconverged_s += _unconverged(new_s, s, tol)
            unconverged_o += _unconverged(new_o, o, tol)
    return unconverged_s, unconverged_o


@njit(cache=True, fastmath=_VECTOR_MATH, error_model="numpy")
def _sweep(s_now, o_now, s_next, o_next, coefficients, het_density, constants):
    """One sweep of both nutrients from s_now, o_now (nx+2, ny+2, nz+2) into the cells of
    s_next, o_next; coefficients (2, nx, ny, nz) = tau D_cell / h^2; constants (tau, floor,
    tol, mu_max, ks_s, ks_o, substrate_per_growth, oxygen_per_growth, maintenance). Returns the
    numbers of cells (S, O) that have not converged."""
    unconverged_s = 0
    unconverged_o = 0
    for i in range(het_density.shape[0]):
        row_s, row_o = _row(i, s_now, o_now, s_next, o_next, coefficients[0], coefficients[1], het_density,
                            constants)
        unconverged_s += row_s
        unconverged_o += row_o
    return unconverged_s, unconverged_o


@njit(cache=True, parallel=True, fastmath=_VECTOR_MATH, error_model="numpy")
def _sweep_threaded(s_now, o_now, s_next, o_next, coefficients, het_density, constants):
    """:func:`_sweep` with the x rows split among threads."""
    unconverged_s = 0
    unconverged_o = 0
    for i in prange(het_density.shape[0]):
        row_s, row_o = _row(i, s_now, o_now, s_next, o_next, coefficients[0], coefficients[1], het_density,
                            constants)
        unconverged_s += row_s
        unconverged_o += row_o
    return unconverged_s, unconverged_o


# below this many cells a sweep (~1 ns a cell) is too short to pay for a parallel region per sweep
THREADED_MIN_CELLS = 1 << 17


@njit(cache=True)
def _lagged_ghosts(source, target, bulk):
    """Ghosts of ``target`` from the cells of ``source`` (the sweep's previous iterate):
    periodic in x and y, mirror at z = 0, 2 bulk - c at the top."""
    nx = source.shape[0] - 2
    ny = source.shape[1] - 2
    nz = source.shape[2] - 2
    for j in range(1, ny + 1):
        for k in range(1, nz + 1):
            target[0, j, k] = source[nx, j, k]
            target[nx + 1, j, k] = source[1, j, k]
    for i in range(1, nx + 1):
        for k in range(1, nz + 1):
            target[i, 0, k] = source[i, ny, k]
            target[i, ny + 1, k] = source[i, 1, k]
    for i in range(1, nx + 1):
        for j in range(1, ny + 1):
            target[i, j, 0] = source[i, j, 1]
            target[i, j, nz + 1] = 2.0 * bulk - source[i, j, nz]


@njit(cache=True)
def _largest_relative_change(new, previous):
    """max |new - previous| / previous over the cells of two padded buffers."""
    largest = 0.0
    for i in range(1, new.shape[0] - 1):
        for j in range(1, new.shape[1] - 1):
            for k in range(1, new.shape[2] - 1):
                largest = max(largest, abs(new[i, j, k] - previous[i, j, k]) / previous[i, j, k])
    return largest


@njit(cache=True)
def pseudo_time_iteration(conc, padded, het_density, diffusion, bulk, h, tau, tol, floor,
                          max_iterations, mu_max, ks_s, ks_o, substrate_per_growth,
                          oxygen_per_growth, maintenance):
    """Run NUFEB's iteration in place on ``conc`` and ``padded``.

    conc (2, nx, ny, nz) kg/m^3 (substrate, oxygen); padded (2, nx+2, ny+2, nz+2) kg/m^3
    (ghosts kept between calls); het_density (nx, ny, nz) kg/m^3; diffusion (2, nx, ny, nz)
    m^2/s per cell; bulk (2,) kg/m^3; h m; tau s. Returns (sweeps, converged (2,) bool, max
    |dc/c| (2,) of each nutrient's last sweep).
    """
    n_nutrients, nx, ny, nz = conc.shape
    # both buffers start as copies, so that the edges, which no sweep writes, are defined
    buffers = ((padded[0].copy(), padded[0].copy()), (padded[1].copy(), padded[1].copy()))
    for n in range(n_nutrients):
        buffers[n][0][1:-1, 1:-1, 1:-1] = conc[n]
    coefficients = diffusion * (tau / (h * h))
    het = np.ascontiguousarray(het_density)
    constants = (tau, floor, tol, mu_max, ks_s, ks_o, substrate_per_growth, oxygen_per_growth, maintenance)
    current = np.zeros(n_nutrients, dtype=np.int64)
    active = np.ones(n_nutrients, dtype=np.bool_)
    converged = np.zeros(n_nutrients, dtype=np.bool_)
    change = np.zeros(n_nutrients)
    sweeps = 0
    threaded = nx * ny * nz >= THREADED_MIN_CELLS
    while True:
        s_now, s_next = buffers[0][current[0]], buffers[0][1 - current[0]]
        o_now, o_next = buffers[1][current[1]], buffers[1][1 - current[1]]
        if threaded:
            unconverged = _sweep_threaded(s_now, o_now, s_next, o_next, coefficients, het, constants)
        else:
            unconverged = _sweep(s_now, o_now, s_next, o_next, coefficients, het, constants)
        sweeps += 1
        last = sweeps >= max_iterations
        for n in range(n_nutrients):
            if active[n]:
                _lagged_ghosts(buffers[n][current[n]], buffers[n][1 - current[n]], bulk[n])
                current[n] = 1 - current[n]
                if unconverged[n] == 0:
                    converged[n] = True
                    active[n] = False
                if not active[n] or last:
                    change[n] = _largest_relative_change(buffers[n][current[n]], buffers[n][1 - current[n]])
        if converged.all() or last:
            break
    for n in range(n_nutrients):
        padded[n] = buffers[n][current[n]]
        conc[n] = buffers[n][current[n]][1:-1, 1:-1, 1:-1]
    return sweeps, converged, change
