"""Velocity Verlet with a displacement cap (LAMMPS fix nve/limit), SPEC section 6."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from porofilm.sim.kernels.neighbors import minimum_image


@njit(cache=True, inline="always")
def _kicked(velocities, forces, mass, i, half_dt, speed_limit):
    """Particle i's velocity after v += half_dt f / m, rescaled so that |v| <= speed_limit."""
    inv_m = half_dt / mass[i]
    vx = velocities[i, 0] + forces[i, 0] * inv_m
    vy = velocities[i, 1] + forces[i, 1] * inv_m
    vz = velocities[i, 2] + forces[i, 2] * inv_m
    vsq = vx * vx + vy * vy + vz * vz
    if vsq > speed_limit * speed_limit:
        scale = speed_limit / math.sqrt(vsq)
        vx *= scale
        vy *= scale
        vz *= scale
    return vx, vy, vz


@njit(cache=True, inline="always")
def _half_kick_range(velocities, forces, mass, first, stop, half_dt, speed_limit):
    """:func:`half_kick` of particles first .. stop - 1."""
    for i in range(first, stop):
        vx, vy, vz = _kicked(velocities, forces, mass, i, half_dt, speed_limit)
        velocities[i, 0] = vx
        velocities[i, 1] = vy
        velocities[i, 2] = vz


@njit(cache=True, parallel=True)
def half_kick(velocities, forces, mass, count, half_dt, speed_limit):
    """v += half_dt f / m, then rescale v so that |v| <= speed_limit (m/s)."""
    for chunk in prange(_chunks(count)):
        _half_kick_range(velocities, forces, mass, chunk * CHUNK, min(count, (chunk + 1) * CHUNK), half_dt,
                         speed_limit)


@njit(cache=True)
def half_kick_one_thread(velocities, forces, mass, count, half_dt, speed_limit):
    """:func:`half_kick` outside a parallel region: the same values, and on one thread about
    half the cost (4.4 against 7 ns per particle at 5700 particles)."""
    _half_kick_range(velocities, forces, mass, 0, count, half_dt, speed_limit)


CHUNK = 4096
"""Particles per chunk of the parallel integrator passes."""


@njit(cache=True, inline="always")
def _chunks(count):
    return max(1, (count + CHUNK - 1) // CHUNK)


@njit(cache=True, inline="always")
def _kick_drift_range(positions, velocities, forces, mass, reference, first, stop, half_dt, dt, speed_limit, box,
                      periodic, measured):
    """:func:`kick_drift` of particles first .. stop - 1: (bad particles, largest squared
    speed, largest squared displacement if ``measured``, else 0)."""
    length_x, length_y, length_z = box[0], box[1], box[2]
    periodic_x, periodic_y = periodic[0], periodic[1]
    bad = 0
    fastest = 0.0
    worst = 0.0
    for i in range(first, stop):
        vx, vy, vz = _kicked(velocities, forces, mass, i, half_dt, speed_limit)
        velocities[i, 0] = vx
        velocities[i, 1] = vy
        velocities[i, 2] = vz
        fastest = max(fastest, vx * vx + vy * vy + vz * vz)
        x = _wrapped(positions[i, 0] + dt * vx, length_x, periodic_x)
        y = _wrapped(positions[i, 1] + dt * vy, length_y, periodic_y)
        z = positions[i, 2] + dt * vz
        positions[i, 0] = x
        positions[i, 1] = y
        positions[i, 2] = z
        inside = (x >= 0.0) & (x <= length_x) & (y >= 0.0) & (y <= length_y) & (z >= 0.0) & (z <= length_z)
        bad += not inside
        if measured:
            dx = minimum_image(x - reference[i, 0], length_x, periodic_x)
            dy = minimum_image(y - reference[i, 1], length_y, periodic_y)
            dz = z - reference[i, 2]
            worst = max(worst, dx * dx + dy * dy + dz * dz)
    return bad, fastest, worst


@njit(cache=True, inline="always")
def _moved_sq(measure_displacement, measured, worst):
    """The largest squared displacement as :func:`kick_drift` reports it."""
    if measured:
        return worst
    if measure_displacement:
        return np.inf
    return -1.0


@njit(cache=True, parallel=True)
def kick_drift(
    positions, velocities, forces, mass, reference, count, half_dt, dt, speed_limit, box, periodic, measure_displacement
):
    """The first half of a step in one pass: :func:`half_kick`, then the drift x += dt v.

    Periodic axes are wrapped into [0, L). A particle is bad when a coordinate is not finite or
    its centre left [0, L_z] (through a z wall) or [0, L] on a walled x or y axis.

    With ``measure_displacement``, also measures against ``reference`` (rows >= count, m;
    positions of the last neighbour-list build) the largest squared displacement (m^2) for the
    Verlet-list check; it is infinite when the reference has fewer rows than ``count``, and -1
    when not measured.
    Returns (number of bad particles, largest squared speed of the drift (m^2/s^2), largest
    squared displacement).
    """
    measured = measure_displacement and reference.shape[0] >= count
    chunks = _chunks(count)
    chunk_bad = np.zeros(chunks, dtype=np.int64)
    chunk_fastest = np.zeros(chunks)
    chunk_worst = np.zeros(chunks)
    for chunk in prange(chunks):
        bad, fastest, worst = _kick_drift_range(
            positions, velocities, forces, mass, reference, chunk * CHUNK, min(count, (chunk + 1) * CHUNK), half_dt,
            dt, speed_limit, box, periodic, measured,
        )
        chunk_bad[chunk] = bad
        chunk_fastest[chunk] = fastest
        chunk_worst[chunk] = worst
    return chunk_bad.sum(), chunk_fastest.max(), _moved_sq(measure_displacement, measured, chunk_worst.max())


@njit(cache=True)
def kick_drift_one_thread(
    positions, velocities, forces, mass, reference, count, half_dt, dt, speed_limit, box, periodic, measure_displacement
):
    """:func:`kick_drift` outside a parallel region: the same values (its reductions are a count
    and maxima), and on one thread about 0.55 of the cost (14 against 25 ns per particle)."""
    measured = measure_displacement and reference.shape[0] >= count
    bad, fastest, worst = _kick_drift_range(
        positions, velocities, forces, mass, reference, 0, count, half_dt, dt, speed_limit, box, periodic, measured,
    )
    return bad, fastest, _moved_sq(measure_displacement, measured, worst)


@njit(cache=True, inline="always")
def _wrapped(x, length, periodic):
    """x wrapped into [0, length) on a periodic axis (one period at most), else x."""
    if periodic:
        if x >= length:
            x -= length
        elif x < 0.0:
            x += length
    return x
