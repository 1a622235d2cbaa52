"""Cell-scaffold contact through the scaffold's signed distance function (SPEC section 5).

A particle whose signed distance s to the solid is below its inner radius r feels the wall
contact force of the z walls along the SDF gradient g (unit, pointing into the fluid):
F = (k_w (r - s) - m gamma_w (v . g)) g.
"""

from __future__ import annotations

from numba import njit, prange


@njit(cache=True, inline="always")
def _signed_distance(code, params, grid, grid_origin, grid_spacing, x, y, z):
    # the analytic families skip the grid arrays, which cost ~30 ns a call in numba
    if code == CODE_GRID:
        return sdf_and_gradient(code, params, grid, grid_origin, grid_spacing, x, y, z)
    return analytic_sdf_and_gradient(code, params, x, y, z)

from porofilm.geometry.kernels import CODE_GRID, analytic_sdf_and_gradient, sdf_and_gradient


@njit(cache=True, parallel=True)
def scaffold_forces(
    positions, velocities, radius, mass, count, code, params, grid, grid_origin, grid_spacing,
    stiffness, damping, forces, signed_distance,
):
    """Add the scaffold contact force to ``forces``; store each particle's s in signed_distance
    (for particles farther than their radius from the material slab, the distance to the slab,
    a lower bound of s)."""
    analytic = code != CODE_GRID
    for i in prange(count):
        r = radius[i]
        if analytic:
            # the families' solid lies in the material slab [params[2], params[3]] along z, so the
            # distance to the slab bounds the distance to the solid from below
            gap = max(params[2] - positions[i, 2], positions[i, 2] - params[3])
            if gap >= r:
                signed_distance[i] = gap
                continue
        s, gx, gy, gz = _signed_distance(
            code, params, grid, grid_origin, grid_spacing, positions[i, 0], positions[i, 1], positions[i, 2]
        )
        signed_distance[i] = s
        if s < r:
            vn = velocities[i, 0] * gx + velocities[i, 1] * gy + velocities[i, 2] * gz
            magnitude = stiffness * (r - s) - mass[i] * damping * vn
            forces[i, 0] += magnitude * gx
            forces[i, 1] += magnitude * gy
            forces[i, 2] += magnitude * gz


@njit(cache=True, parallel=True)
def project_out_of_solid(positions, radius, count, code, params, grid, grid_origin, grid_spacing, box, depth_fraction):
    """Move particles whose centre lies deeper than ``depth_fraction`` x r into the scaffold's
    surface layer (s < depth_fraction r) out along the gradient to s = r; returns how many moved.

    Division and EPS extraction place new particles without regard to the scaffold; this puts
    any that landed inside solid back in the pores before forces act. z stays within [r, L_z - r].
    """
    moved = 0
    for i in prange(count):
        r = radius[i]
        for _ in range(4):
            s, gx, gy, gz = _signed_distance(
                code, params, grid, grid_origin, grid_spacing, positions[i, 0], positions[i, 1], positions[i, 2]
            )
            if s >= depth_fraction * r:
                break
            shift = r - s
            positions[i, 0] = (positions[i, 0] + shift * gx) % box[0]
            positions[i, 1] = (positions[i, 1] + shift * gy) % box[1]
            positions[i, 2] = min(max(positions[i, 2] + shift * gz, r), box[2] - r)
            if _ == 0:
                moved += 1
    return moved
