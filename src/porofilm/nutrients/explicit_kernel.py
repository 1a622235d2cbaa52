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

Implementation: both nutrients are updated in one pass over the cells (the reaction computed
in the same pass from the current iterate), from one padded buffer per nutrient into a second
one, whose ghosts are written from the first's cells; the buffers then swap, so no sweep copies
the cells. The stencil uses tau D_cell / h^2 precomputed per cell, and the two Monod saturations
share one division. Grids of at least
``THREADED_MIN_CELLS`` cells split the rows of x among threads (the result does not depend on
how many).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


_VECTOR_MATH = {"contract", "nnan", "ninf", "nsz", "reassoc"}


@njit(cache=True, inline="always", fastmath=_VECTOR_MATH)
def _update(buffer, coefficient, rate, i, j, k, floor, tol):
    """New value of one cell (i, j, k index the padded buffer) and |new - old| - tol old, which
    is negative exactly where |new - old| / old < tol (old > 0): the convergence test without
    a division."""
    centre = buffer[i, j, k]
    neighbours = (buffer[i - 1, j, k] + buffer[i + 1, j, k]) + (buffer[i, j - 1, k] + buffer[i, j + 1, k]) + (
        buffer[i, j, k - 1] + buffer[i, j, k + 1]
    )
    value = centre + coefficient * (neighbours - 6.0 * centre) + rate
    value = value if value > 0.0 else floor
    return value, abs(value - centre) - tol * centre


@njit(cache=True, inline="always", fastmath=_VECTOR_MATH)
def _sweep_row(i, buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max, ks_s, ks_o,
               substrate_per_growth, oxygen_per_growth, maintenance, row_excess):
    """One x row i of a sweep of the active nutrients from buffers[current[n], n] into the other
    buffer; row_excess[n, i] receives the row's max |dc| - tol c (negative: converged there)."""
    ny, nz = het_density.shape[1], het_density.shape[2]
    s_now = buffers[current[0], 0]
    o_now = buffers[current[1], 1]
    s_next = buffers[1 - current[0], 0]
    o_next = buffers[1 - current[1], 1]
    update_s = active[0]
    update_o = active[1]
    worst_s = -np.inf
    worst_o = -np.inf
    for j in range(ny):
        for k in range(nz):
            x = het_density[i, j, k]
            s = s_now[i + 1, j + 1, k + 1]
            o = o_now[i + 1, j + 1, k + 1]
            # both Monod saturations over one denominator: one division a cell
            substrate_denominator = ks_s + s
            oxygen_denominator = ks_o + o
            shared = 1.0 / (substrate_denominator * oxygen_denominator)
            oxygen_term = o * substrate_denominator * shared
            r1 = mu_max * (s * oxygen_denominator * shared) * oxygen_term
            if update_s:
                value, change = _update(
                    s_now, coefficients[0, i, j, k], -substrate_per_growth * (r1 * x) * tau, i + 1, j + 1, k + 1,
                    floor, tol,
                )
                s_next[i + 1, j + 1, k + 1] = value
                worst_s = max(worst_s, change)
            if update_o:
                rate = (-oxygen_per_growth * r1 * x - maintenance * oxygen_term * x) * tau
                value, change = _update(o_now, coefficients[1, i, j, k], rate, i + 1, j + 1, k + 1, floor, tol)
                o_next[i + 1, j + 1, k + 1] = value
                worst_o = max(worst_o, change)
    row_excess[0, i] = worst_s
    row_excess[1, i] = worst_o


@njit(cache=True, fastmath=_VECTOR_MATH)
def _fused_sweep(buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max, ks_s, ks_o,
                 substrate_per_growth, oxygen_per_growth, maintenance, row_excess):
    """One sweep (see :func:`_sweep_row`): buffers (2, 2, nx+2, ny+2, nz+2), coefficients
    (2, nx, ny, nz) = tau D_cell / h^2, row_excess (2, nx)."""
    for i in range(het_density.shape[0]):
        _sweep_row(i, buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max, ks_s, ks_o,
                   substrate_per_growth, oxygen_per_growth, maintenance, row_excess)


@njit(cache=True, parallel=True, fastmath=_VECTOR_MATH)
def _fused_sweep_threaded(buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max, ks_s,
                          ks_o, substrate_per_growth, oxygen_per_growth, maintenance, row_excess):
    """:func:`_fused_sweep` with the x rows split among threads."""
    for i in prange(het_density.shape[0]):
        _sweep_row(i, buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max, ks_s, ks_o,
                   substrate_per_growth, oxygen_per_growth, maintenance, row_excess)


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
    buffers = np.empty((2,) + padded.shape)
    buffers[0] = padded
    buffers[0, :, 1:-1, 1:-1, 1:-1] = conc
    coefficients = diffusion * (tau / (h * h))
    current = np.zeros(n_nutrients, dtype=np.int64)
    active = np.ones(n_nutrients, dtype=np.bool_)
    converged = np.zeros(n_nutrients, dtype=np.bool_)
    change = np.zeros(n_nutrients)
    row_excess = np.zeros((n_nutrients, nx))
    sweeps = 0
    threaded = nx * ny * nz >= THREADED_MIN_CELLS
    while True:
        if threaded:
            _fused_sweep_threaded(buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max,
                                  ks_s, ks_o, substrate_per_growth, oxygen_per_growth, maintenance, row_excess)
        else:
            _fused_sweep(buffers, current, active, het_density, coefficients, tau, floor, tol, mu_max, ks_s, ks_o,
                         substrate_per_growth, oxygen_per_growth, maintenance, row_excess)
        sweeps += 1
        last = sweeps >= max_iterations
        for n in range(n_nutrients):
            if active[n]:
                _lagged_ghosts(buffers[current[n], n], buffers[1 - current[n], n], bulk[n])
                current[n] = 1 - current[n]
                if row_excess[n].max() < 0.0:
                    converged[n] = True
                    active[n] = False
                if not active[n] or last:
                    change[n] = _largest_relative_change(buffers[current[n], n], buffers[1 - current[n], n])
        if converged.all() or last:
            break
    for n in range(n_nutrients):
        padded[n] = buffers[current[n], n]
        conc[n] = buffers[current[n], n, 1:-1, 1:-1, 1:-1]
    return sweeps, converged, change
