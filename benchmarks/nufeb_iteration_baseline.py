"""The NUFEB-mode iteration as it was written first, cell by cell with a copy per sweep: the
baseline that benchmarks/bench_nufeb_iteration.py times the current kernel against."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _reaction(conc, het_density, reaction, mu_max, ks_s, ks_o, substrate_per_growth,
              oxygen_per_growth, maintenance):
    nx, ny, nz = het_density.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                x = het_density[i, j, k]
                if x == 0.0:
                    reaction[0, i, j, k] = 0.0
                    reaction[1, i, j, k] = 0.0
                    continue
                s = conc[0, i, j, k]
                o = conc[1, i, j, k]
                r1 = mu_max * (s / (ks_s + s)) * (o / (ks_o + o))
                reaction[0, i, j, k] = -substrate_per_growth * (r1 * x)
                reaction[1, i, j, k] = -oxygen_per_growth * r1 * x - maintenance * (o / (ks_o + o)) * x


@njit(cache=True)
def _sweep(c, p, diff, reaction, h, tau, floor):
    """One explicit update of one nutrient; returns max |dc/c_prev|. c (nx,ny,nz), p padded."""
    nx, ny, nz = c.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                p[i + 1, j + 1, k + 1] = c[i, j, k]
    max_change = 0.0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                d = diff[i, j, k]
                centre = p[i + 1, j + 1, k + 1]
                j_right = d * (p[i + 2, j + 1, k + 1] - centre) / h
                j_left = d * (centre - p[i, j + 1, k + 1]) / h
                j_x = (j_right - j_left) / h
                j_fwd = d * (p[i + 1, j + 2, k + 1] - centre) / h
                j_bwd = d * (centre - p[i + 1, j, k + 1]) / h
                j_y = (j_fwd - j_bwd) / h
                j_up = d * (p[i + 1, j + 1, k + 2] - centre) / h
                j_down = d * (centre - p[i + 1, j + 1, k]) / h
                j_z = (j_up - j_down) / h
                value = centre + (j_x + j_y + j_z + reaction[i, j, k]) * tau
                if not value > 0.0:
                    value = floor
                c[i, j, k] = value
                change = abs((value - centre) / centre)
                if change > max_change:
                    max_change = change
    return max_change


@njit(cache=True)
def _refresh_ghosts(p, bulk):
    """Ghost layer from the inner part of ``p`` (the previous sweep's cells)."""
    nx = p.shape[0] - 2
    ny = p.shape[1] - 2
    nz = p.shape[2] - 2
    for j in range(1, ny + 1):
        for k in range(1, nz + 1):
            p[0, j, k] = p[nx, j, k]
            p[nx + 1, j, k] = p[1, j, k]
    for i in range(1, nx + 1):
        for k in range(1, nz + 1):
            p[i, 0, k] = p[i, ny, k]
            p[i, ny + 1, k] = p[i, 1, k]
    for i in range(1, nx + 1):
        for j in range(1, ny + 1):
            p[i, j, 0] = p[i, j, 1]
            p[i, j, nz + 1] = 2.0 * bulk - p[i, j, nz]


@njit(cache=True)
def pseudo_time_iteration(conc, padded, het_density, diffusion, bulk, h, tau, tol, floor,
                          max_iterations, mu_max, ks_s, ks_o, substrate_per_growth,
                          oxygen_per_growth, maintenance):
    """Run NUFEB's iteration in place on ``conc`` and ``padded``.

    conc (2, nx, ny, nz) kg/m^3; padded (2, nx+2, ny+2, nz+2) kg/m^3 (ghosts kept between
    calls); het_density (nx, ny, nz) kg/m^3; diffusion (2, nx, ny, nz) m^2/s per cell;
    bulk (2,) kg/m^3; h m; tau s. Returns (sweeps, converged (2,) bool, last max |dc/c| (2,)).
    """
    n_nutrients = conc.shape[0]
    converged = np.zeros(n_nutrients, dtype=np.bool_)
    change = np.zeros(n_nutrients)
    reaction = np.zeros(conc.shape)
    sweeps = 0
    while True:
        _reaction(conc, het_density, reaction, mu_max, ks_s, ks_o, substrate_per_growth,
                  oxygen_per_growth, maintenance)
        sweeps += 1
        for n in range(n_nutrients):
            if converged[n]:
                continue
            change[n] = _sweep(conc[n], padded[n], diffusion[n], reaction[n], h, tau, floor)
            _refresh_ghosts(padded[n], bulk[n])
        for n in range(n_nutrients):
            if not converged[n] and change[n] < tol:
                converged[n] = True
        if converged.all() or sweeps >= max_iterations:
            break
    return sweeps, converged, change
