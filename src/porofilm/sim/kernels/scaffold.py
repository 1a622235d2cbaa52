"""Cell-scaffold contact through the scaffold's signed distance function (SPEC section 5).

A particle whose signed distance s to the solid is below its inner radius r feels the wall
contact force of the z walls along the SDF gradient g (unit, pointing into the fluid):
F = (k_w (r - s) - m gamma_w (v . g)) g.
"""

from __future__ import annotations

from numba import njit, prange

from porofilm.geometry.kernels import sdf_and_gradient


@njit(cache=True, parallel=True)
def scaffold_forces(
    positions, velocities, radius, mass, count, code, params, grid, grid_origin, grid_spacing,
    stiffness, damping, forces, signed_distance,
):
    """Add the scaffold contact force to ``forces``; store each particle's s in signed_distance."""
    for i in prange(count):
        s, gx, gy, gz = sdf_and_gradient(
            code, params, grid, grid_origin, grid_spacing, positions[i, 0], positions[i, 1], positions[i, 2]
        )
        signed_distance[i] = s
        r = radius[i]
        if s < r:
            vn = velocities[i, 0] * gx + velocities[i, 1] * gy + velocities[i, 2] * gz
            magnitude = stiffness * (r - s) - mass[i] * damping * vn
            forces[i, 0] += magnitude * gx
            forces[i, 1] += magnitude * gy
            forces[i, 2] += magnitude * gz
