"""Forces of the NUFEB v1 model (Li et al. 2019, PLOS Comput Biol), SPEC section 5.

:func:`particle_forces` assigns ``forces`` (count, 3) in N; the scaffold contact
(``kernels.scaffold``) adds to it. Positions in m, velocities in m/s, masses in kg.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from porofilm.sim.kernels.neighbors import minimum_image
from porofilm.sim.kernels.pair_ranges import ADHERES, PARTNER, adhesion_end, may_act
from porofilm.sim.kernels.twin import parallel_kernel

@njit(cache=True, inline="always")
def adhesion_mass(species, mass, eps_mass, i):
    """EPS mass that binds particle i: its own mass for an EPS particle, its shell for a HET."""
    return mass[i] if species[i] == 1 else eps_mass[i]


@parallel_kernel()
def binding_masses(species, mass, eps_mass, count, binding):
    """Fill ``binding`` (count,) kg with :func:`adhesion_mass` of every live particle."""
    for i in prange(count):
        binding[i] = adhesion_mass(species, mass, eps_mass, i)


@njit(cache=True, inline="always")
def _feels_a_wall(z, r, outer_r, e, z_high, history_reach, anchor_stiffness):
    """Whether a particle at height z (m), inner and outer radii r and outer_r (m) and binding
    EPS mass e (kg) feels a wall or its anchoring, or keeps a wall's shear history that may need
    a reset (see :func:`_add_wall_forces`). Most particles of a colony do not."""
    nearer = min(z, z_high - z)
    return nearer < r + history_reach or (
        anchor_stiffness > 0.0 and e > 0.0 and nearer * nearer <= 2.0 * outer_r * outer_r
    )


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _add_wall_forces(
    fx, fy, fz, i, positions, velocities, radius, outer_radius, mass, binding, z_high, wall_stiffness, wall_damping,
    wall_tangential_stiffness, wall_friction, dt, update_history, history_reach, anchor_stiffness, wall_shear,
):
    """(fx, fy, fz) N plus the force on particle i from the walls at z = 0 and z = z_high and
    their anchoring, for a particle that :func:`_feels_a_wall`.

    Compiled apart from the force pass and called only for those particles: inlined, its
    rarely taken branches cost the pass about 30 ns a particle (a colony at step 6000, 204 of
    8111 particles near a wall: 38 against 8 ns for the wall and drag part of the row).

    Wall contact (LAMMPS wall/gran hooke/history, no tangential damping): for a particle whose
    inner radius overlaps a wall, normal force k_w (r - d) - m_i gamma_w v_n along the wall
    normal, and a tangential history spring F_t = -k_t s with s the accumulated tangential
    displacement ``wall_shear[i, wall]`` (m), capped at ``wall_friction`` x |F_n| (Coulomb);
    s resets when contact ends. ``wall_tangential_stiffness`` = 0 disables the spring.
    ``history_reach`` (m): how far from a wall a particle can be that touched it at the previous
    evaluation (the caller's bound on the displacement since, or infinity); the history of a
    particle farther than r + history_reach is zero and is not read.
    Anchoring (NUFEB fix walladh): with binding mass e > 0 and distance d to the nearer wall
    with d^2 <= 2 R^2, F = k_anc e (R - d) along that wall's normal (R the outer radius).
    """
    z = positions[i, 2]
    r = radius[i]
    for wall in range(2):
        if wall == 0:
            d = z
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
        elif d < r + history_reach and (
            wall_shear[i, wall, 0] != 0.0 or wall_shear[i, wall, 1] != 0.0 or wall_shear[i, wall, 2] != 0.0
        ):
            # contact ended: reset the history (written only then: most particles touch no wall)
            wall_shear[i, wall, 0] = 0.0
            wall_shear[i, wall, 1] = 0.0
            wall_shear[i, wall, 2] = 0.0
    e = binding[i]
    if anchor_stiffness > 0.0 and e > 0.0:
        above = z_high - z
        if z < above:
            d = z
            normal = 1.0
        else:
            d = above
            normal = -1.0
        R = outer_radius[i]
        if d * d <= 2.0 * R * R:
            fz += anchor_stiffness * e * (R - d) * normal
    return fx, fy, fz


SKIP_IDLE_BELOW = 0.2
"""Share of a build's listed pairs acting (``pair_ranges.may_act``, counted by the list build in
``neighbors``) below which the force pass tests each pair before computing its force. The list
keeps every pair that may come within reach before the next build, a Verlet skin (0.5 um)
ahead, so in a loose colony most listed pairs act on no step: 11-13 % act in the unconfined
paper-box colony, and the test saves their square root, division, partner loads and scatter
(force pass 1.26-1.33x, docs/performance.md). Where the colony is compressed (30-40 %
in contact late in a membrane run) the branch mispredicts more than it saves (0.85-0.90x); the
measured crossover lies between 21 % (1.04x) and 25.5 % (0.97x)."""


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _pair_force(
    dx, dy, dz, dsq, radsum, outer_sum, vxi, vyi, vzi, mi, ei, j, adheres, velocities, mass, binding,
    contact_stiffness, contact_damping, adhesion_stiffness,
):
    """Force on i from j (N), for x_i - x_j = (dx, dy, dz) m at squared distance ``dsq`` (m^2),
    with radius sum ``radsum`` r_i + r_j and outer sum ``outer_sum`` R_i + R_j (m); see
    :func:`particle_forces`.

    Both laws are scaled by 1 / d and brought over the one denominator (m_i + m_j) d^2, so that
    a pair costs one square root and one division; they share the factor d (m_i + m_j), and the
    law is selected by comparing d itself (no squared thresholds). ``adheres``: the pair is one
    of the adhesion list's (marked at the list build, ``pair_ranges.ADHERES``).
    """
    d = math.sqrt(dsq)
    # (v_i - v_j) . (x_i - x_j) = v_n d
    approach = (vxi - velocities[j, 0]) * dx + (vyi - velocities[j, 1]) * dy + (vzi - velocities[j, 2]) * dz
    mj = mass[j]
    total = mi + mj
    d_total = d * total
    contact = contact_stiffness * (radsum - d) * d_total - mi * contact_damping * mj * approach
    contact = contact if d < radsum else 0.0
    adhesive = adheres & (d > outer_sum) & (d < adhesion_end(outer_sum))
    adhesion = (ei + binding[j]) * adhesion_stiffness * (outer_sum - d) * d_total
    adhesion = adhesion if adhesive else 0.0
    scale = (contact + adhesion) / (total * dsq)
    return scale * dx, scale * dy, scale * dz


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _row_forces(
    fx, fy, fz, i, offsets, indices, xi, yi, zi, vxi, vyi, vzi, ri, outer_i, mi, ei, positions, velocities, radius,
    outer_radius, mass, binding, length_x, length_y, wrap_x, wrap_y, contact_stiffness, contact_damping,
    adhesion_stiffness, skip_idle, buffer,
):
    """(fx, fy, fz) N plus, in row order, the pair forces on i over its row of the list, adding
    -F to ``buffer[j]``; the minimum image only on the axes flagged ``wrap_x`` / ``wrap_y``; with
    ``skip_idle``, only for the pairs that ``pair_ranges.may_act`` (the same bits either way)."""
    # unsigned q and j: no negative-index wraparound code in the hottest loop (1.2x)
    for q in range(np.uint64(offsets[i]), np.uint64(offsets[i + 1])):
        listed = indices[q]
        j = listed & PARTNER
        dx = minimum_image(xi - positions[j, 0], length_x, wrap_x)
        dy = minimum_image(yi - positions[j, 1], length_y, wrap_y)
        dz = zi - positions[j, 2]
        adheres = (listed & ADHERES) != 0
        dsq = dx * dx + dy * dy + dz * dz
        radsum = ri + radius[j]
        outer_sum = outer_i + outer_radius[j]
        if not skip_idle or may_act(dsq, radsum, outer_sum, adheres):
            gx, gy, gz = _pair_force(
                dx, dy, dz, dsq, radsum, outer_sum, vxi, vyi, vzi, mi, ei, j, adheres, velocities, mass, binding,
                contact_stiffness, contact_damping, adhesion_stiffness,
            )
            fx += gx
            fy += gy
            fz += gz
            buffer[j, 0] -= gx
            buffer[j, 1] -= gy
            buffer[j, 2] -= gz
    return fx, fy, fz


MIN_BLOCK_ROWS = 2048
"""Rows of the force pass's smallest block: below two of them the pass is one block."""
MAX_BLOCKS = 16
"""Most blocks of the force pass: each block's scatter reaches past its rows by about a
neighbour row of columns, and that stretch is cleared and summed once per block."""


def block_layout(count: int) -> tuple[int, int]:
    """(blocks, rows per block) of the force pass for ``count`` particles: a function of the
    count alone, so that the sum of the forces does not depend on the thread count."""
    blocks = max(1, min(MAX_BLOCKS, count // MIN_BLOCK_ROWS))
    return blocks, max(1, -(-count // blocks))


@parallel_kernel()
def block_extents(offsets, indices, count, block_rows, high, base):
    """For block b (rows [b block_rows, (b+1) block_rows) of the half list ``offsets`` /
    ``indices``): ``high[b]`` one past the last row it writes (its own rows and their
    partners j > i) and, for b >= 1, ``base[b]`` where its stretch of rows
    [b block_rows, high[b]) starts in the spill array (block 0 writes the forces themselves,
    ``base[0]`` = 0); returns the spill rows needed (0 for one block). The stretches follow
    each other after ``block_rows`` rows left unused, so that row j of block b is spill row
    base[b] - b block_rows + j >= 0. Depends on the list only: computed once per build."""
    blocks = high.shape[0]
    for b in prange(blocks):
        first = b * block_rows
        stop = min(count, first + block_rows)
        h = stop
        for q in range(offsets[first], offsets[stop]):
            h = max(h, np.int64(indices[q] & PARTNER) + 1)
        high[b] = h
    if blocks < 2:
        base[:] = 0
        return 0
    base[0] = 0
    total = block_rows
    for b in range(1, blocks):
        base[b] = total
        total += high[b] - b * block_rows
    return total


@njit(cache=True)
def _first_block_reaching(block_high, block, first_row):
    """The first block whose rows reach ``first_row``, the first row of ``block`` (a block
    writes no row before its own first)."""
    lowest = block
    for earlier in range(block - 1, -1, -1):
        if block_high[earlier] > first_row:
            lowest = earlier
    return lowest


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _block_forces(
    b, positions, velocities, radius, outer_radius, mass, binding, offsets, indices, count, box, periodic,
    list_cutoff, contact_stiffness, contact_damping, adhesion_stiffness,
    wall_stiffness, wall_damping, wall_tangential_stiffness, wall_friction, dt, update_history, history_reach,
    anchor_stiffness, drag, skip_idle, wall_shear, forces, spill, block_rows, block_high, block_base,
):
    """Block b of :func:`particle_forces`: its rows' forces, and -F on their partners, into
    ``forces`` (b = 0) or the block's stretch of ``spill``. One compiled function for both
    entry points, so that they compute the same bits."""
    length_x = box[0]
    length_y = box[1]
    first = b * block_rows
    buffer = forces if b == 0 else spill[block_base[b] - first:]
    for i in range(first, block_high[b]):
        buffer[i, 0] = 0.0
        buffer[i, 1] = 0.0
        buffer[i, 2] = 0.0
    for i in range(first, min(count, first + block_rows)):
        xi = positions[i, 0]
        yi = positions[i, 1]
        zi = positions[i, 2]
        # drag (LAMMPS fix viscous): F = -drag v, drag in kg/s
        fx = -drag * velocities[i, 0]
        fy = -drag * velocities[i, 1]
        fz = -drag * velocities[i, 2]
        if _feels_a_wall(zi, radius[i], outer_radius[i], binding[i], box[2], history_reach, anchor_stiffness):
            fx, fy, fz = _add_wall_forces(
                fx, fy, fz, i, positions, velocities, radius, outer_radius, mass, binding, box[2], wall_stiffness,
                wall_damping, wall_tangential_stiffness, wall_friction, dt, update_history, history_reach,
                anchor_stiffness, wall_shear,
            )
        wrap_x = periodic[0] and (xi < list_cutoff or xi > length_x - list_cutoff)
        wrap_y = periodic[1] and (yi < list_cutoff or yi > length_y - list_cutoff)
        fx, fy, fz = _row_forces(
            fx, fy, fz, i, offsets, indices, xi, yi, zi, velocities[i, 0], velocities[i, 1], velocities[i, 2],
            radius[i], outer_radius[i], mass[i], binding[i], positions, velocities, radius, outer_radius, mass,
            binding, length_x, length_y, wrap_x, wrap_y, contact_stiffness, contact_damping, adhesion_stiffness,
            skip_idle, buffer,
        )
        buffer[i, 0] += fx
        buffer[i, 1] += fy
        buffer[i, 2] += fz


@njit(cache=True)
def _gather_spill(c, forces, spill, count, block_rows, block_high, block_base):
    """Rows of block c >= 1 of :func:`particle_forces`: what block 0 wrote to ``forces`` (0
    where it wrote nothing) plus the stretches of blocks 1..c that reach them, in block order.

    Each stretch reaches one run of the block's rows, from its first on, and is added over that
    run in a loop over flat views, which vectorizes: each row gets the same additions in the
    same order as a loop over rows adding every block that reaches it, which cost 3.5-10.5 ns
    per particle (docs/performance.md)."""
    first = c * block_rows
    stop = min(count, first + block_rows)
    flat_forces = forces.reshape(-1)
    flat_spill = spill.reshape(-1)
    unreached = flat_forces[3 * max(first, min(block_high[0], stop)):3 * stop]
    for k in range(unreached.shape[0]):
        unreached[k] = 0.0
    for source in range(max(1, _first_block_reaching(block_high, c, first)), c + 1):
        end = min(stop, block_high[source])
        if end <= first:
            continue
        start = block_base[source] - source * block_rows + first
        target = flat_forces[3 * first:3 * end]
        added = flat_spill[3 * start:3 * (start + end - first)]
        for k in range(target.shape[0]):
            target[k] += added[k]


@parallel_kernel(error_model="numpy")
def particle_forces(
    positions, velocities, radius, outer_radius, mass, binding, offsets, indices, count, box, periodic,
    list_cutoff, contact_stiffness, contact_damping, adhesion_stiffness,
    wall_stiffness, wall_damping, wall_tangential_stiffness, wall_friction, dt, update_history, history_reach,
    anchor_stiffness, drag, skip_idle, wall_shear, forces, spill, block_rows, block_high, block_base,
):
    """All forces but the scaffold's, into ``forces`` (count, 3) N: pairs, walls, anchoring, drag.

    Pairs, from the half list ``offsets`` (count+1,) int64 / ``indices`` (n_pairs,) uint32 of
    ``neighbors.NeighbourListBuilder``, built with cell size ``list_cutoff`` (m):
    Contact (LAMMPS gran/hooke, normal part): for overlap delta = r_i + r_j - d > 0,
    F_i = (k_n delta - m_eff gamma_n v_n) n_ij, m_eff = m_i m_j / (m_i + m_j),
    v_n = (v_i - v_j) . n_ij, n_ij the unit vector from j to i.
    Adhesion (NUFEB fix epsadh, flag 1): for the pairs marked ``pair_ranges.ADHERES`` at the
    build, when R_i + R_j < d < 2 (R_i + R_j), F_i = -(e_i + e_j) k_e (d - R_i - R_j) n_ij, with
    e the binding EPS mass ``binding`` (count,) kg from :func:`binding_masses`.
    Units: k_n N/m, gamma_n 1/s, k_e 1/s^2.
    For a pair that is computed, both laws are evaluated and the one that applies is selected
    without a branch (contact needs d < r_i + r_j <= R_i + R_j, adhesion d > R_i + R_j, so at
    most one does). With ``skip_idle`` (:data:`SKIP_IDLE_BELOW`) a pair is computed only where
    ``pair_ranges.may_act``; otherwise every listed pair is, the pairs out of reach adding
    exactly 0. A particle farther than ``list_cutoff`` from both ends of a periodic axis skips
    the minimum image on it: any partner it interacts with is then closer than half the box on
    that axis.
    Per particle, drag F = -drag v (LAMMPS fix viscous, kg/s) and, near a wall,
    :func:`_add_wall_forces` (walls at z = 0 and z = box[2], k_w N/m, gamma_w 1/s, k_t N/m,
    friction coefficient, dt s and reach m for the shear history, anchoring k_anc 1/s^2),
    evaluated in the same pass, while the particle's data are loaded.

    The rows are cut into blocks of ``block_rows`` (:func:`block_layout`, fixed by the count);
    block 0 accumulates F_i and -F_i on j into ``forces``, block b >= 1 into its own stretch of
    ``spill``, rows [b block_rows, block_high[b]) at ``block_base[b]`` (:func:`block_extents`);
    the blocks' rows i are then added to ``forces`` in block order. The summation order is
    fixed by the particles and the list, never by the threads that ran the blocks: any thread
    count gives the same forces bit for bit. Block 0 writes forces rather than a stretch
    because on a periodic x axis its first columns have partners in the last ones, so its
    stretch would span every row.
    """
    blocks = block_high.shape[0]
    for b in prange(blocks):
        _block_forces(
            b, positions, velocities, radius, outer_radius, mass, binding, offsets, indices, count, box, periodic,
            list_cutoff, contact_stiffness, contact_damping, adhesion_stiffness, wall_stiffness, wall_damping,
            wall_tangential_stiffness, wall_friction, dt, update_history, history_reach, anchor_stiffness, drag,
            skip_idle, wall_shear, forces, spill, block_rows, block_high, block_base,
        )
    if blocks > 1:
        for c in prange(1, blocks):
            _gather_spill(c, forces, spill, count, block_rows, block_high, block_base)
