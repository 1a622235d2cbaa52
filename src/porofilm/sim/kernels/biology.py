"""Growth, division and EPS extraction of the NUFEB v1 model (SPEC sections 2-4).

Masses in kg, radii in m, densities in kg/m^3, times in s. Random draws come from
:func:`porofilm.sim.kernels.random.uniform01` keyed by (seed, step, particle id, draw index).
"""

from __future__ import annotations

import math

from numba import njit, prange

from porofilm.sim.kernels.random import uniform01

FOUR_THIRDS_PI = 4.0 * math.pi / 3.0
SEPARATION = 1.005

DRAW_DIVISION_SPLIT = 0
DRAW_DIVISION_THETA = 1
DRAW_DIVISION_PHI = 2
DRAW_EXTRACTION_SPLIT = 3
DRAW_EXTRACTION_THETA = 4
DRAW_EXTRACTION_PHI = 5


@njit(cache=True, inline="always")
def radius_of(volume):
    """Radius (m) of a sphere of this volume (m^3)."""
    return (volume / FOUR_THIRDS_PI) ** (1.0 / 3.0)


@njit(cache=True, inline="always")
def grid_index(x, spacing, n):
    """Grid cell along one axis: floor(x / spacing) clipped to [0, n-1]."""
    k = int(math.floor(x / spacing))
    return min(max(k, 0), n - 1)


@njit(cache=True)
def deposit_biomass(positions, mass, species, count, spacing, het_density, biomass_present):
    """HET mass per grid-cell volume (kg/m^3) and which cells hold any particle.

    het_density (nx, ny, nz) float64 and biomass_present (nx, ny, nz) bool are overwritten.
    """
    het_density[:] = 0.0
    biomass_present[:] = False
    nx, ny, nz = het_density.shape
    inv_volume = 1.0 / (spacing * spacing * spacing)
    for i in range(count):
        a = grid_index(positions[i, 0], spacing, nx)
        b = grid_index(positions[i, 1], spacing, ny)
        c = grid_index(positions[i, 2], spacing, nz)
        biomass_present[a, b, c] = True
        if species[i] == 0:
            het_density[a, b, c] += mass[i] * inv_volume


@njit(cache=True, parallel=True)
def grow(
    positions, radius, outer_radius, mass, eps_mass, species, count, spacing, substrate, oxygen,
    mu_max, ks_substrate, ks_oxygen, yield_het, yield_eps, decay, maintenance,
    het_density_kg_m3, eps_density_kg_m3, dt_bio,
):
    """One explicit Monod growth update of every HET (NUFEB update_biomass).

    r1 = mu_max S/(Ks_S + S) O/(Ks_O + O) (oxygen factor 1 when Ks_O = 0) at the particle's grid
    cell; g0 = r1 - decay - maintenance; g1 = (Y_EPS/Y_HET) r1.
    m <- m (1 + g0 dt); shell m_eps <- 4/3 pi (R^3 - r^3) rho_EPS + g1 m_new dt (the shell mass
    is taken from the current geometry, as NUFEB does); then r and R from the masses.
    EPS particles do not grow.
    """
    nx, ny, nz = substrate.shape
    for i in prange(count):
        if species[i] != 0:
            continue
        a = grid_index(positions[i, 0], spacing, nx)
        b = grid_index(positions[i, 1], spacing, ny)
        c = grid_index(positions[i, 2], spacing, nz)
        s = substrate[a, b, c]
        o = oxygen[a, b, c]
        r1 = mu_max * s / (ks_substrate + s)
        if ks_oxygen > 0.0:
            r1 *= o / (ks_oxygen + o)
        g0 = r1 - decay - maintenance
        g1 = (yield_eps / yield_het) * r1
        r = radius[i]
        R = outer_radius[i]
        new_mass = mass[i] * (1.0 + g0 * dt_bio)
        shell = FOUR_THIRDS_PI * (R * R * R - r * r * r) * eps_density_kg_m3 + g1 * new_mass * dt_bio
        mass[i] = new_mass
        eps_mass[i] = shell
        outer_radius[i] = radius_of(new_mass / het_density_kg_m3 + shell / eps_density_kg_m3)
        radius[i] = radius_of(new_mass / het_density_kg_m3)


@njit(cache=True, inline="always")
def _direction(seed, step, ident, theta_draw, phi_draw, nufeb_polar):
    theta = 2.0 * math.pi * uniform01(seed, step, ident, theta_draw)
    u = uniform01(seed, step, ident, phi_draw)
    if nufeb_polar:
        phi = math.pi * u
        cos_phi = math.cos(phi)
        sin_phi = math.sin(phi)
    else:
        cos_phi = 1.0 - 2.0 * u
        sin_phi = math.sqrt(max(0.0, 1.0 - cos_phi * cos_phi))
    return math.cos(theta) * sin_phi, math.sin(theta) * sin_phi, cos_phi


@njit(cache=True, inline="always")
def _place(positions, row, x0, y0, z0, ux, uy, uz, distance, keep_clear, box, periodic, clamp_periodic):
    target = (x0 + distance * ux, y0 + distance * uy, z0 + distance * uz)
    for axis in range(3):
        x = target[axis]
        length = box[axis]
        if axis < 2 and periodic[axis] and not clamp_periodic:
            x = x % length
        elif x - keep_clear < 0.0:
            x = keep_clear
        elif x + keep_clear > length:
            x = length - keep_clear
        positions[row, axis] = x


@njit(cache=True, inline="always")
def _start_history(velocities, wall_shear, ident, new, parent, new_ident):
    """A new particle moves with its parent, has no wall history and takes the next id."""
    for axis in range(3):
        velocities[new, axis] = velocities[parent, axis]
        wall_shear[new, 0, axis] = 0.0
        wall_shear[new, 1, axis] = 0.0
    ident[new] = new_ident


@njit(cache=True)
def divide_and_extract(
    positions, velocities, wall_shear, species, radius, outer_radius, mass, eps_mass, ident,
    count, next_ident, seed, step, box, periodic, division_diameter, eps_ratio,
    het_density_kg_m3, eps_density_kg_m3, nufeb_quirks,
):
    """Division (SPEC 3) of every HET with 2 r >= division_diameter, then EPS extraction (SPEC 4)
    from every HET with R / r > eps_ratio. Appends daughters and EPS particles after row
    ``count``; the arrays must have room for ``count + 3 * n_het`` rows.

    ``nufeb_quirks``: draw the polar angle uniformly in [0, pi] and clamp periodic axes to the box
    as NUFEB does; otherwise draw directions uniformly on the sphere and wrap periodic axes.
    Returns (new count, new next_ident, divisions, extractions).
    """
    n = count
    divisions = 0
    extractions = 0
    for i in range(count):
        if species[i] != 0 or 2.0 * radius[i] < division_diameter:
            continue
        key = ident[i]
        split = 0.4 + 0.2 * uniform01(seed, step, key, DRAW_DIVISION_SPLIT)
        ux, uy, uz = _direction(seed, step, key, DRAW_DIVISION_THETA, DRAW_DIVISION_PHI, nufeb_quirks)
        x0 = positions[i, 0]
        y0 = positions[i, 1]
        z0 = positions[i, 2]
        child_mass = mass[i] - mass[i] * split
        child_shell = eps_mass[i] - eps_mass[i] * split
        mass[i] = mass[i] * split
        eps_mass[i] = eps_mass[i] * split
        radius[i] = radius_of(mass[i] / het_density_kg_m3)
        outer_radius[i] = radius_of(mass[i] / het_density_kg_m3 + eps_mass[i] / eps_density_kg_m3)
        _place(positions, i, x0, y0, z0, ux, uy, uz, SEPARATION * outer_radius[i], outer_radius[i],
               box, periodic, nufeb_quirks)
        species[n] = 0
        mass[n] = child_mass
        eps_mass[n] = child_shell
        radius[n] = radius_of(child_mass / het_density_kg_m3)
        outer_radius[n] = radius_of(child_mass / het_density_kg_m3 + child_shell / eps_density_kg_m3)
        _place(positions, n, x0, y0, z0, ux, uy, uz, -SEPARATION * outer_radius[n], outer_radius[n],
               box, periodic, nufeb_quirks)
        _start_history(velocities, wall_shear, ident, n, i, next_ident)
        next_ident += 1
        n += 1
        divisions += 1
    after_division = n
    for i in range(after_division):
        if species[i] != 0:
            continue
        r = radius[i]
        R = outer_radius[i]
        if R / r <= eps_ratio:
            continue
        key = ident[i]
        shell = FOUR_THIRDS_PI * (R * R * R - r * r * r) * eps_density_kg_m3
        split = 0.4 + 0.2 * uniform01(seed, step, key, DRAW_EXTRACTION_SPLIT)
        kept = shell * split
        released = shell - kept
        eps_mass[i] = kept
        outer_radius[i] = radius_of(mass[i] / het_density_kg_m3 + kept / eps_density_kg_m3)
        ux, uy, uz = _direction(seed, step, key, DRAW_EXTRACTION_THETA, DRAW_EXTRACTION_PHI, nufeb_quirks)
        child_radius = radius_of(released / eps_density_kg_m3)
        species[n] = 1
        mass[n] = released
        eps_mass[n] = 0.0
        radius[n] = child_radius
        outer_radius[n] = child_radius
        _place(positions, n, positions[i, 0], positions[i, 1], positions[i, 2], ux, uy, uz,
               -SEPARATION * (child_radius + outer_radius[i]), child_radius, box, periodic, nufeb_quirks)
        _start_history(velocities, wall_shear, ident, n, i, next_ident)
        next_ident += 1
        n += 1
        extractions += 1
    return n, next_ident, divisions, extractions

