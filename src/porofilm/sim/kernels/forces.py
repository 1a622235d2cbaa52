"""Forces of the NUFEB v1 model (Li et al. 2019, PLOS Comput Biol), SPEC section 5.

All kernels write into ``forces`` (count, 3) in N. Pair forces assign; the per-particle
kernels that follow add. Positions in m, velocities in m/s, masses in kg.
"""

from __future__ import annotations

import math

from numba import njit, prange

from porofilm.sim.kernels.neighbors import minimum_image


@njit(cache=True, inline="always")
def adhesion_mass(species, mass, eps_mass, i):
    """EPS mass that binds particle i: its own mass for an EPS particle, its shell for a HET."""
    return mass[i] if species[i] == 1 else eps_mass[i]


@njit(cache=True, parallel=True)
def pair_forces(
    positions, velocities, radius, outer_radius, mass, eps_mass, species, offsets, indices, count,
    box, periodic, contact_stiffness, contact_damping, adhesion_stiffness, adhesion_reach, forces,
):
    """Hookean normal contact on inner radii plus EPS adhesion on outer radii, from a full list.

    Contact (LAMMPS gran/hooke, normal part): for overlap delta = r_i + r_j - d > 0,
    F_i = (k_n delta - m_eff gamma_n v_n) n_ij, m_eff = m_i m_j / (m_i + m_j),
    v_n = (v_i - v_j) . n_ij, n_ij the unit vector from j to i.
    Adhesion (NUFEB fix epsadh, flag 1): for R_i + R_j < d < 2 (R_i + R_j) and
    d < r_i + r_j + adhesion_reach, F_i = -(e_i + e_j) k_e (d - R_i - R_j) n_ij, with e the
    binding EPS mass (:func:`adhesion_mass`). ``adhesion_reach`` is NUFEB's neighbour skin
    (adhesion acts only on listed pairs); pass infinity to drop that limit.
    Units: k_n N/m, gamma_n 1/s, k_e 1/s^2.
    """
    for i in prange(count):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        xi = positions[i, 0]
        yi = positions[i, 1]
        zi = positions[i, 2]
        ri = radius[i]
        Ri = outer_radius[i]
        mi = mass[i]
        ei = adhesion_mass(species, mass, eps_mass, i)
        for q in range(offsets[i], offsets[i + 1]):
            j = indices[q]
            dx = minimum_image(xi - positions[j, 0], box[0], periodic[0])
            dy = minimum_image(yi - positions[j, 1], box[1], periodic[1])
            dz = zi - positions[j, 2]
            dsq = dx * dx + dy * dy + dz * dz
            radsum = ri + radius[j]
            if dsq < radsum * radsum:
                d = math.sqrt(dsq)
                rinv = 1.0 / d
                nx = dx * rinv
                ny = dy * rinv
                nz = dz * rinv
                vn = (
                    (velocities[i, 0] - velocities[j, 0]) * nx
                    + (velocities[i, 1] - velocities[j, 1]) * ny
                    + (velocities[i, 2] - velocities[j, 2]) * nz
                )
                meff = mi * mass[j] / (mi + mass[j])
                magnitude = contact_stiffness * (radsum - d) - meff * contact_damping * vn
                fx += magnitude * nx
                fy += magnitude * ny
                fz += magnitude * nz
            outer_sum = Ri + outer_radius[j]
            if dsq > outer_sum * outer_sum and dsq < 4.0 * outer_sum * outer_sum:
                reach = radsum + adhesion_reach
                if dsq < reach * reach:
                    binding = ei + adhesion_mass(species, mass, eps_mass, j)
                    if binding > 0.0:
                        d = math.sqrt(dsq)
                        magnitude = -binding * adhesion_stiffness * (d - outer_sum) / d
                        fx += magnitude * dx
                        fy += magnitude * dy
                        fz += magnitude * dz
        forces[i, 0] = fx
        forces[i, 1] = fy
        forces[i, 2] = fz


@njit(cache=True, parallel=True)
def wall_and_body_forces(
    positions, velocities, radius, outer_radius, mass, eps_mass, species, count,
    z_low, z_high, wall_stiffness, wall_damping, wall_tangential_stiffness, wall_friction,
    dt, update_history, anchor_stiffness, drag, wall_shear, forces,
):
    """Walls at z = z_low and z = z_high, wall anchoring, and viscous drag; added to forces.

    Wall contact (LAMMPS wall/gran hooke/history, no tangential damping): for a particle whose
    inner radius overlaps a wall, normal force k_w (r - d) - m_i gamma_w v_n along the wall
    normal, and a tangential history spring F_t = -k_t s with s the accumulated tangential
    displacement (m), capped at ``wall_friction`` x |F_n| (Coulomb); s resets when contact ends.
    ``wall_tangential_stiffness`` = 0 disables the spring.
    Anchoring (NUFEB fix walladh): with binding mass e > 0 and distance d to the nearer wall
    with d^2 <= 2 R^2, F = k_anc e (R - d) along that wall's normal (R the outer radius).
    Drag (LAMMPS fix viscous): F -= drag v, drag in kg/s.
    """
    for i in prange(count):
        z = positions[i, 2]
        r = radius[i]
        fx = -drag * velocities[i, 0]
        fy = -drag * velocities[i, 1]
        fz = -drag * velocities[i, 2]
        for wall in range(2):
            if wall == 0:
                d = z - z_low
                normal = 1.0
            else:
                d = z_high - z
                normal = -1.0
            if d < r and d > 0.0:
                vn = velocities[i, 2] * normal
                fn = wall_stiffness * (r - d) - mass[i] * wall_damping * vn
                fz += fn * normal
                if wall_tangential_stiffness > 0.0:
                    sx = wall_shear[i, wall, 0]
                    sy = wall_shear[i, wall, 1]
                    if update_history:
                        sx += velocities[i, 0] * dt
                        sy += velocities[i, 1] * dt
                    tx = -wall_tangential_stiffness * sx
                    ty = -wall_tangential_stiffness * sy
                    ft = math.sqrt(tx * tx + ty * ty)
                    cap = wall_friction * abs(fn)
                    if ft > cap:
                        if ft > 0.0:
                            scale = cap / ft
                            sx *= scale
                            sy *= scale
                            tx *= scale
                            ty *= scale
                    fx += tx
                    fy += ty
                    wall_shear[i, wall, 0] = sx
                    wall_shear[i, wall, 1] = sy
                    wall_shear[i, wall, 2] = 0.0
            else:
                wall_shear[i, wall, 0] = 0.0
                wall_shear[i, wall, 1] = 0.0
                wall_shear[i, wall, 2] = 0.0
        e = adhesion_mass(species, mass, eps_mass, i)
        if anchor_stiffness > 0.0 and e > 0.0:
            below = z - z_low
            above = z_high - z
            if below < above:
                d = below
                normal = 1.0
            else:
                d = above
                normal = -1.0
            R = outer_radius[i]
            if d * d <= 2.0 * R * R:
                fz += anchor_stiffness * e * (R - d) * normal
        forces[i, 0] += fx
        forces[i, 1] += fy
        forces[i, 2] += fz
