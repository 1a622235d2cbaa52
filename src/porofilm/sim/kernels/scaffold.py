"""Cell-scaffold contact through the scaffold's signed distance function (SPEC section 5).

Three laws, chosen by ``[scaffold] contact``:

- ``nufeb`` (:func:`listed_lattice_scaffold_forces`): the seed study's scaffold, rigid spheres
  of radius r_s on a cubic lattice of spacing h filling the solid, meeting cells through NUFEB's
  particle-particle laws (pair gran/hooke contact on the inner radii, fix epsadh adhesion on the
  outer radii) sphere by sphere, over the lattice points each particle may meet, listed at each
  neighbour-list build (:func:`lattice_candidates`);
- ``nufeb-layers`` (:func:`rigid_particle_scaffold_forces`): the same spheres smeared over the
  planes parallel to the surface in which they lie (see that function);
- ``wall`` (:func:`scaffold_forces`): a particle whose signed distance s to the solid is below
  its inner radius r feels the wall contact force of the z walls along the SDF gradient g (unit,
  pointing into the fluid): F = (k_w (r - s) - m gamma_w (v . g)) g.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from porofilm.geometry.kernels import CODE_GRID, analytic_sdf_and_gradient, sdf_and_gradient
from porofilm.sim.kernels.pair_ranges import adhesion_end
from porofilm.sim.kernels.twin import parallel_kernel


@njit(cache=True, inline="always")
def _signed_distance(code, params, grid, grid_origin, grid_spacing, x, y, z):
    # the analytic families skip the grid arrays, which cost ~30 ns a call in numba
    if code == CODE_GRID:
        return sdf_and_gradient(code, params, grid, grid_origin, grid_spacing, x, y, z)
    return analytic_sdf_and_gradient(code, params, x, y, z)


@njit(cache=True, inline="always")
def _slab_gap(params, z):
    # the families' solid lies in the material slab [params[2], params[3]] along z, so the
    # distance to the slab bounds the distance to the solid from below
    return max(params[2] - z, z - params[3])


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
            gap = _slab_gap(params, positions[i, 2])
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


@njit(cache=True, inline="always")
def layer_normal_force(t, contact_reach, contact_stiffness, adhesion_from, adhesion_to, adhesion_coefficient):
    """Force on a cell from one plane of scaffold spheres at signed distance t (m; t > 0: the
    plane lies behind the surface, on the solid side of the cell centre), along the surface
    normal (positive away from the plane), divided by the plane's areal density of spheres:
    N m^2 (multiply by spheres per m^2).

    A plane of pair partners with areal density n at distance t exerts, for a central pair law
    f(rho) (positive repulsive), the normal force n 2 pi t int_{|t|}^inf f(rho) d rho (the
    partners at lateral distance q lie at rho^2 = q^2 + t^2, and q dq = rho d rho). With NUFEB's
    laws: contact f = k_n (a - rho) for rho < a = r + r_s (pair gran/hooke on inner radii),
    adhesion f = -M k_e (rho - b) for b < rho < c, b = R + r_s, c = min(2 b, epsadh's list
    cutoff) (fix epsadh flag 1), M = e_cell + e_s, so
    F = pi t [k_n (a - |t|)^2 - M k_e ((c - b)^2 - (max(|t|, b) - b)^2)] (each term where it
    applies). ``adhesion_coefficient`` is M k_e (kg/s^2).
    """
    distance = abs(t)
    force = 0.0
    if distance < contact_reach:
        gap = contact_reach - distance
        force += contact_stiffness * gap * gap
    if distance < adhesion_to and adhesion_to > adhesion_from:
        span = adhesion_to - adhesion_from
        inner = max(distance, adhesion_from) - adhesion_from
        force -= adhesion_coefficient * (span * span - inner * inner)
    return math.pi * t * force


@njit(cache=True, parallel=True)
def rigid_particle_scaffold_forces(
    positions, species, radius, outer_radius, binding, count, code, params, grid, grid_origin, grid_spacing,
    sphere_radius, layer_spacing, layer_depth, sphere_binding_mass, contact_stiffness, adhesion_stiffness,
    adhesion_cutoff, forces, signed_distance,
):
    """Add the force of a rigid-particle scaffold to ``forces`` (count, 3) N, along the SDF
    gradient; store each particle's s in ``signed_distance`` as :func:`scaffold_forces` does.

    The seed study's scaffold is spheres of radius ``sphere_radius`` (m) on a cubic lattice of
    spacing ``layer_spacing`` h (m) at the lattice points inside the solid, held fixed. Locally
    the solid is taken as a half space whose sphere centres lie in planes parallel to the
    surface at depths d_k = ``layer_depth`` + k h (k = 0, 1, ...; layer_depth is the outermost
    plane's depth, h / 2 on average for a lattice at a random offset to the surface), each of
    areal density 1 / h^2, so a cell whose centre is at s from the surface meets planes at
    t_k = s + d_k, each exerting :func:`layer_normal_force`. Cell inner radius r, outer R,
    ``binding`` (count,) kg its adhesion EPS mass; ``sphere_binding_mass`` (kg) the spheres'
    (NUFEB's AtomVecBio::init sets a rigid atom's outer mass to its mass). k_n N/m, k_e 1/s^2;
    ``adhesion_cutoff`` (2,) m: per species (HET, EPS), the centre distance beyond which no
    sphere adheres (``scaffold_contact.adhesion_cutoffs``; infinity for no limit), applied to
    the distance now: a mean over positions has no list to take adhesion pairs from. The normal
    damping m_eff gamma_n v_n (< 1e-30 N at the seed's
    gamma_n = 1e-5 1/s and the speed cap) is left out; like NUFEB's gran/hooke with friction 0,
    the law has no tangential part.
    """
    analytic = code != CODE_GRID
    areal_density = 1.0 / (layer_spacing * layer_spacing)
    for i in prange(count):
        r = radius[i]
        contact_reach = r + sphere_radius
        adhesion_from = outer_radius[i] + sphere_radius
        adhesion_to = min(adhesion_end(adhesion_from), adhesion_cutoff[species[i]])
        reach = max(contact_reach, adhesion_to)
        if analytic:
            gap = _slab_gap(params, positions[i, 2])
            if gap + layer_depth >= reach:
                signed_distance[i] = gap
                continue
        s, gx, gy, gz = _signed_distance(
            code, params, grid, grid_origin, grid_spacing, positions[i, 0], positions[i, 1], positions[i, 2]
        )
        signed_distance[i] = s
        first = s + layer_depth
        if first >= reach:
            continue
        coefficient = (binding[i] + sphere_binding_mass) * adhesion_stiffness
        k = max(0, math.ceil((-reach - first) / layer_spacing))
        magnitude = 0.0
        while True:
            t = first + k * layer_spacing
            if t >= reach:
                break
            magnitude += layer_normal_force(
                t, contact_reach, contact_stiffness, adhesion_from, adhesion_to, coefficient
            )
            k += 1
        magnitude *= areal_density
        forces[i, 0] += magnitude * gx
        forces[i, 1] += magnitude * gy
        forces[i, 2] += magnitude * gz


@njit(cache=True, parallel=True)
def project_out_of_solid(
    positions, radius, count, code, params, grid, grid_origin, grid_spacing, box, depth_fraction, depth_offset,
    target_fraction,
):
    """Move particles whose centre lies deeper in the solid than s = ``depth_fraction`` r -
    ``depth_offset`` out along the gradient to s = ``target_fraction`` r; returns how many moved.

    Division and EPS extraction place new particles without regard to the scaffold; this puts
    any that landed where the contact law cannot free them back in the pores before forces act.
    z stays within [r, L_z - r].
    """
    moved = 0
    for i in prange(count):
        r = radius[i]
        threshold = depth_fraction * r - depth_offset
        for attempt in range(4):
            s, gx, gy, gz = _signed_distance(
                code, params, grid, grid_origin, grid_spacing, positions[i, 0], positions[i, 1], positions[i, 2]
            )
            if s >= threshold:
                break
            shift = target_fraction * r - s
            positions[i, 0] = (positions[i, 0] + shift * gx) % box[0]
            positions[i, 1] = (positions[i, 1] + shift * gy) % box[1]
            positions[i, 2] = min(max(positions[i, 2] + shift * gz, r), box[2] - r)
            if attempt == 0:
                moved += 1
    return moved


@njit(cache=True, inline="always")
def _lattice_point(a, n, spacing, length, periodic):
    """(index in [0, n), coordinate in m) of lattice column a along an axis of n points; the
    coordinate is the image of the point nearest column a when the axis is periodic, and the index
    is -1 outside a walled axis."""
    if 0 <= a < n:
        return a, (a + 0.5) * spacing
    if not periodic:
        return -1, 0.0
    index = a % n
    return index, (index + 0.5) * spacing + length * ((a - index) // n)


@njit(cache=True, fastmath={"contract"})
def _candidates_of_block(
    t, blocks, positions, species, radius, outer_radius, count, occupied, columns, slab, box, periodic,
    sphere_radius, spacing, adhesion_cutoff, margin, counts, points, capacity,
):
    """Block t of :func:`lattice_candidates`: particles [t count / blocks, (t+1) count / blocks)
    write their points in order from row t ``capacity`` of ``points`` on (rows past the block's
    last all land on it); returns the number of points found, more than capacity - 1 if the
    block overflowed. Compiled apart and called from the parallel loop on every thread count:
    the same body compiled into a one-thread twin contracts its multiply-adds differently
    (docs/performance.md), which would make the lists depend on the thread count."""
    n_x, n_y = occupied.shape[0], occupied.shape[1]
    first_slot = t * capacity
    last_slot = first_slot + capacity - 1
    written = first_slot
    for i in range(t * count // blocks, (t + 1) * count // blocks):
        own_first = written
        xi = positions[i, 0]
        yi = positions[i, 1]
        zi = positions[i, 2]
        # no adhesion before the next build beyond 2 (R + r_s) plus the particle's travel
        cutoff = min(adhesion_cutoff[species[i]], adhesion_end(outer_radius[i] + sphere_radius) + margin)
        reach = max(radius[i] + sphere_radius + margin, cutoff)
        contact_sq = (radius[i] + sphere_radius + margin) ** 2
        if zi + reach > slab[0] and zi - reach < slab[1]:
            span = int(math.ceil(reach / spacing))
            cx = int(math.floor(xi / spacing))
            cy = int(math.floor(yi / spacing))
            # the layers within reach, one more each way (the distance test decides)
            lowest = int(math.floor((zi - reach) / spacing - 0.5))
            highest = int(math.floor((zi + reach) / spacing - 0.5)) + 2
            for a in range(cx - span, cx + span + 1):
                ia, px = _lattice_point(a, n_x, spacing, box[0], periodic[0])
                if ia < 0:
                    continue
                dx = xi - px
                if abs(dx) >= reach:
                    continue
                for b in range(cy - span, cy + span + 1):
                    ib, py = _lattice_point(b, n_y, spacing, box[1], periodic[1])
                    if ib < 0:
                        continue
                    dy = yi - py
                    lateral = dx * dx + dy * dy
                    if lateral >= reach * reach:
                        continue
                    for c in range(max(columns[ia, ib, 0], lowest), min(columns[ia, ib, 1], highest)):
                        dz = zi - (c + 0.5) * spacing
                        dsq = lateral + dz * dz
                        adheres = dsq < cutoff * cutoff
                        if not occupied[ia, ib, c] or not (adheres or dsq < contact_sq):
                            continue
                        row = min(written, last_slot)
                        points[row, 0] = px
                        points[row, 1] = py
                        points[row, 2] = (c + 0.5) * spacing
                        points[row, 3] = 1.0 if adheres else 0.0
                        written += 1
        counts[i] = written - own_first
    return written - first_slot


@njit(cache=True, parallel=True)
def lattice_candidates(
    positions, species, radius, outer_radius, count, occupied, columns, slab, box, periodic, sphere_radius, spacing,
    adhesion_cutoff, margin, counts, points, capacity, fills,
):
    """The sphere-lattice points each particle may meet before the next list build, for
    :func:`listed_lattice_scaffold_forces`, in the order x column, y column, z ascending.

    The lattice: spheres of radius ``sphere_radius`` (m) at the points ((i + 1/2) h,
    (j + 1/2) h, (k + 1/2) h), h = ``spacing`` (m), flagged in ``occupied`` (n_x, n_y, n_z) bool
    (the points inside the solid); ``columns`` (n_x, n_y, 2) int64 each column's first and
    one-past-last occupied z index (:func:`lattice_columns`), so that empty columns (a membrane's
    holes) cost nothing; ``slab`` (2,) m the z range holding every occupied point's sphere; x and y
    wrap where ``periodic``. A point closer than the particle's ``adhesion_cutoff[species]`` (m)
    adheres to it until the next build, as a pair of NUFEB's epsadh list does
    (``neighbors.ListPruning``); a point is kept when it adheres or lies within contact
    reach r + r_s plus ``margin`` (m): with ``margin`` the Verlet skin, a point left out cannot
    touch the particle before the next build, since radii change only where there is one and no
    particle moves half the skin in between.

    One pass: the particles are cut into ``fills.shape[0]`` blocks, block t writing its
    particles' points in order into rows [t capacity, (t+1) capacity) of ``points`` (at least
    blocks x capacity, 4) and their numbers into ``counts`` (count,) int64; ``fills[t]`` gets the
    block's total, more than capacity - 1 if it overflowed (then call again with more room).
    Each point is its centre (``points[:, :3]``, m, at the periodic image nearest the particle's
    position then) and 1 where it adheres, else 0 (``points[:, 3]``).
    ``neighbors.close_block_gaps`` then joins the blocks: the lists do not depend on the number
    of blocks.
    """
    blocks = fills.shape[0]
    for t in prange(blocks):
        fills[t] = _candidates_of_block(
            t, blocks, positions, species, radius, outer_radius, count, occupied, columns, slab, box, periodic,
            sphere_radius, spacing, adhesion_cutoff, margin, counts, points, capacity,
        )


LISTED_CHUNK = 512
"""Particles per task of the parallel :func:`listed_lattice_scaffold_forces`."""


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _listed_forces_of_rows(
    first_row, stop_row, positions, radius, outer_radius, binding, starts, points, reference, box,
    sphere_radius, sphere_binding_mass, contact_stiffness, adhesion_stiffness, forces,
):
    """:func:`listed_lattice_scaffold_forces` for the particles [first_row, stop_row); one
    compiled function for both entry points, so that they compute the same bits.

    Each particle's points are taken twice: first each point's force over distance, in a loop
    without a dependence from point to point, which the compiler vectorizes (4 points at a time
    in AVX2, over the flat view of ``points``: its rows as (total, 4) have a stride the compiler
    cannot see); then the sum of the force vectors in point order, as one loop would add them."""
    longest = 0
    for i in range(first_row, stop_row):
        longest = max(longest, starts[i + 1] - starts[i])
    scale = np.empty(longest)
    flat = points.reshape(-1)
    for i in range(first_row, stop_row):
        first = starts[i]
        last = starts[i + 1]
        if first == last:
            continue
        # back to the side of the box the particle was on at the build
        xi = positions[i, 0] - box[0] * round((positions[i, 0] - reference[i, 0]) / box[0])
        yi = positions[i, 1] - box[1] * round((positions[i, 1] - reference[i, 1]) / box[1])
        zi = positions[i, 2]
        contact_reach = radius[i] + sphere_radius
        adhesion_from = outer_radius[i] + sphere_radius
        adhesion_to = adhesion_end(adhesion_from)
        coefficient = (binding[i] + sphere_binding_mass) * adhesion_stiffness
        # a view from the particle's first point: indexed from 0, the loop vectorizes
        own = flat[4 * first: 4 * last]
        for k in range(last - first):
            dx = xi - own[4 * k]
            dy = yi - own[4 * k + 1]
            dz = zi - own[4 * k + 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            # selected, not branched on: which law applies is as good as random from point to point
            contact = contact_stiffness * (contact_reach - d) if d < contact_reach else 0.0
            adhesive = (own[4 * k + 3] > 0.0) & (d > adhesion_from) & (d < adhesion_to)
            adhesion = -coefficient * (d - adhesion_from) if adhesive else 0.0
            scale[k] = (contact + adhesion) / d
        fx = 0.0
        fy = 0.0
        fz = 0.0
        for k in range(last - first):
            fx += scale[k] * (xi - own[4 * k])
            fy += scale[k] * (yi - own[4 * k + 1])
            fz += scale[k] * (zi - own[4 * k + 2])
        forces[i, 0] += fx
        forces[i, 1] += fy
        forces[i, 2] += fz


@parallel_kernel()
def listed_lattice_scaffold_forces(
    positions, radius, outer_radius, binding, count, starts, points, reference, box,
    sphere_radius, sphere_binding_mass, contact_stiffness, adhesion_stiffness, forces,
):
    """Add the force of a rigid-particle scaffold to ``forces`` (count, 3) N, sphere by sphere,
    over the points :func:`lattice_candidates` listed at the last build (``starts``, ``points``;
    ``reference`` (count, 3) m the positions then).

    Each sphere acts on a cell with NUFEB's pair laws, as in ``forces._pair_force``: contact
    k_n (r + r_s - d) on inner radii, and, for the points marked as adhering at the build,
    adhesion -(e + e_s) k_e (d - R - r_s) for R + r_s < d < 2 (R + r_s), with
    ``sphere_binding_mass`` e_s (kg) and the cell's ``binding`` e (kg); normal damping is left out
    as in :func:`rigid_particle_scaffold_forces`. A particle that crossed a periodic side since
    the build (its x or y differs from the reference by more than half the box) is taken back
    across it.
    """
    for chunk in prange((count + LISTED_CHUNK - 1) // LISTED_CHUNK):
        _listed_forces_of_rows(
            chunk * LISTED_CHUNK, min(count, (chunk + 1) * LISTED_CHUNK), positions, radius, outer_radius, binding,
            starts, points, reference, box, sphere_radius, sphere_binding_mass, contact_stiffness,
            adhesion_stiffness, forces,
        )


def lattice_columns(occupied):
    """Each column's occupied z range of a sphere lattice ``occupied`` (n_x, n_y, n_z) bool:
    (n_x, n_y, 2) int64, the first occupied index and one past the last (0, 0 for an empty
    column)."""
    n_z = occupied.shape[2]
    any_point = occupied.any(axis=2)
    first = np.where(any_point, occupied.argmax(axis=2), 0)
    last = np.where(any_point, n_z - occupied[:, :, ::-1].argmax(axis=2), 0)
    return np.ascontiguousarray(np.stack([first, last], axis=2).astype(np.int64))
