"""Velocity Verlet with a displacement cap (LAMMPS fix nve/limit), SPEC section 6."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from porofilm.sim.kernels.neighbors import minimum_image
from porofilm.sim.kernels.twin import parallel_kernel


@njit(cache=True, inline="always", error_model="numpy")
def _kicked(velocities, forces, mass, i, half_dt, speed_limit):
    """Particle i's velocity after v += half_dt f / m, rescaled so that |v| <= speed_limit;
    ``velocities`` and ``forces`` flat (3 count,) views of the (count, 3) arrays.

    The rescaling is selected rather than branched on, so that the passes vectorize (the
    flat views give the compiler the constant stride that the 2-D arrays hide); an unscaled
    velocity is multiplied by exactly 1."""
    inv_m = half_dt / mass[i]
    vx = velocities[3 * i] + forces[3 * i] * inv_m
    vy = velocities[3 * i + 1] + forces[3 * i + 1] * inv_m
    vz = velocities[3 * i + 2] + forces[3 * i + 2] * inv_m
    vsq = vx * vx + vy * vy + vz * vz
    scale = speed_limit / math.sqrt(vsq)
    scale = scale if vsq > speed_limit * speed_limit else 1.0
    return vx * scale, vy * scale, vz * scale


@njit(cache=True, inline="always", error_model="numpy")
def _half_kick_chunk(velocities, forces, mass, half_dt, speed_limit):
    """:func:`half_kick` of one chunk's particles: ``mass`` (k,) and flat (3 k,) views."""
    for i in range(mass.shape[0]):
        vx, vy, vz = _kicked(velocities, forces, mass, i, half_dt, speed_limit)
        velocities[3 * i] = vx
        velocities[3 * i + 1] = vy
        velocities[3 * i + 2] = vz


@parallel_kernel(error_model="numpy")
def half_kick(velocities, forces, mass, count, half_dt, speed_limit):
    """v += half_dt f / m, then rescale v so that |v| <= speed_limit (m/s); ``velocities``
    and ``forces`` (rows >= count, 3) C-contiguous."""
    flat_v = velocities.reshape(-1)
    flat_f = forces.reshape(-1)
    for chunk in prange(_chunks(count)):
        first, stop = chunk * CHUNK, min(count, (chunk + 1) * CHUNK)
        _half_kick_chunk(flat_v[3 * first:3 * stop], flat_f[3 * first:3 * stop], mass[first:stop], half_dt, speed_limit)


CHUNK = 4096
"""Particles per chunk of the parallel integrator passes. Each chunk's loop runs over views of
its own rows from index 0: over a range first .. stop of the whole arrays it does not vectorize
(half kick 8-16 ns per particle against 3 on views)."""


@njit(cache=True, inline="always")
def _chunks(count):
    return max(1, (count + CHUNK - 1) // CHUNK)


@njit(cache=True, inline="always", error_model="numpy")
def _kick_drift_chunk(positions, velocities, forces, mass, half_dt, dt, speed_limit, box, periodic):
    """:func:`kick_drift` of one chunk's particles: ``mass`` (k,) and flat (3 k,) views;
    returns the number of bad particles."""
    length_x, length_y, length_z = box[0], box[1], box[2]
    periodic_x, periodic_y = periodic[0], periodic[1]
    bad = 0
    for i in range(mass.shape[0]):
        vx, vy, vz = _kicked(velocities, forces, mass, i, half_dt, speed_limit)
        velocities[3 * i] = vx
        velocities[3 * i + 1] = vy
        velocities[3 * i + 2] = vz
        x = _wrapped(positions[3 * i] + dt * vx, length_x, periodic_x)
        y = _wrapped(positions[3 * i + 1] + dt * vy, length_y, periodic_y)
        z = positions[3 * i + 2] + dt * vz
        positions[3 * i] = x
        positions[3 * i + 1] = y
        positions[3 * i + 2] = z
        inside = (x >= 0.0) & (x <= length_x) & (y >= 0.0) & (y <= length_y) & (z >= 0.0) & (z <= length_z)
        bad += np.int64(not inside)
    return bad


@njit(cache=True, inline="always", error_model="numpy")
def _stale_in_chunk(positions, reference, box, periodic, stale_distance):
    """How many of one chunk's particles lie farther than ``stale_distance`` (m) from
    ``reference`` (flat (3 k,) views). Its own loop, and a count rather than a maximum, so that
    both it and the kick's loop vectorize."""
    length_x, length_y = box[0], box[1]
    periodic_x, periodic_y = periodic[0], periodic[1]
    stale_sq = stale_distance * stale_distance
    stale = 0
    for i in range(positions.shape[0] // 3):
        dx = minimum_image(positions[3 * i] - reference[3 * i], length_x, periodic_x)
        dy = minimum_image(positions[3 * i + 1] - reference[3 * i + 1], length_y, periodic_y)
        dz = positions[3 * i + 2] - reference[3 * i + 2]
        stale += np.int64(dx * dx + dy * dy + dz * dz > stale_sq)
    return stale


@njit(cache=True, error_model="numpy")
def _kick_drift_one_thread(
    positions, velocities, forces, mass, reference, count, half_dt, dt, speed_limit, box, periodic, measure_displacement,
    stale_distance,
):
    """:func:`kick_drift` on one thread, in one pass over all particles: the same values (its
    reductions are counts). The twin compiled from kick_drift's chunked source took 10-25 %
    longer a particle where it measured the displacement."""
    measured = measure_displacement and reference.shape[0] >= count
    flat_x = positions.reshape(-1)[: 3 * count]
    bad = _kick_drift_chunk(flat_x, velocities.reshape(-1)[: 3 * count], forces.reshape(-1)[: 3 * count], mass[:count],
                            half_dt, dt, speed_limit, box, periodic)
    stale = 0
    if measured:
        stale = _stale_in_chunk(flat_x, reference.reshape(-1)[: 3 * count], box, periodic, stale_distance)
    return bad, _stale_count(measure_displacement, measured, stale, count)


@parallel_kernel(one_thread=_kick_drift_one_thread, error_model="numpy")
def kick_drift(
    positions, velocities, forces, mass, reference, count, half_dt, dt, speed_limit, box, periodic, measure_displacement,
    stale_distance,
):
    """The first half of a step in one pass: :func:`half_kick`, then the drift x += dt v.

    Periodic axes are wrapped into [0, L). A particle is bad when a coordinate is not finite or
    its centre left [0, L_z] (through a z wall) or [0, L] on a walled x or y axis.

    With ``measure_displacement``, also counts the particles farther than ``stale_distance``
    (m) from where ``reference`` (rows >= count, m; positions of the last neighbour-list build)
    has them, for the Verlet-list check; all ``count`` when the reference has fewer rows, 0 when
    not measured. Every array C-contiguous, (rows >= count, 3) or (rows >= count,).
    Returns (number of bad particles, number of stale particles). Every particle's speed after
    the pass is at most ``speed_limit`` (m/s), which bounds its drift.
    """
    measured = measure_displacement and reference.shape[0] >= count
    flat_x, flat_v, flat_f = positions.reshape(-1), velocities.reshape(-1), forces.reshape(-1)
    flat_reference = reference.reshape(-1)
    chunks = _chunks(count)
    chunk_bad = np.zeros(chunks, dtype=np.int64)
    chunk_stale = np.zeros(chunks, dtype=np.int64)
    for chunk in prange(chunks):
        first, stop = chunk * CHUNK, min(count, (chunk + 1) * CHUNK)
        rows = slice(3 * first, 3 * stop)
        chunk_bad[chunk] = _kick_drift_chunk(flat_x[rows], flat_v[rows], flat_f[rows], mass[first:stop], half_dt, dt,
                                             speed_limit, box, periodic)
        if measured:
            chunk_stale[chunk] = _stale_in_chunk(flat_x[rows], flat_reference[rows], box, periodic, stale_distance)
    return chunk_bad.sum(), _stale_count(measure_displacement, measured, chunk_stale.sum(), count)


@njit(cache=True, inline="always")
def _stale_count(measure_displacement, measured, stale, count):
    """The stale particles as :func:`kick_drift` reports them."""
    if measure_displacement and not measured:
        return count
    return stale


@njit(cache=True, inline="always")
def _wrapped(x, length, periodic):
    """x wrapped into [0, length) on a periodic axis (one period at most), else x."""
    if periodic:
        if x >= length:
            x -= length
        elif x < 0.0:
            x += length
    return x
