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


@njit(cache=True, parallel=True)
def half_kick(velocities, forces, mass, count, half_dt, speed_limit):
    """v += half_dt f / m, then rescale v so that |v| <= speed_limit (m/s)."""
    for i in prange(count):
        vx, vy, vz = _kicked(velocities, forces, mass, i, half_dt, speed_limit)
        velocities[i, 0] = vx
        velocities[i, 1] = vy
        velocities[i, 2] = vz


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
    size = 4096
    chunks = max(1, (count + size - 1) // size)
    chunk_bad = np.zeros(chunks, dtype=np.int64)
    chunk_fastest = np.zeros(chunks)
    chunk_worst = np.zeros(chunks)
    for chunk in prange(chunks):
        bad = 0
        fastest = 0.0
        worst = 0.0
        for i in range(chunk * size, min(count, (chunk + 1) * size)):
            vx, vy, vz = _kicked(velocities, forces, mass, i, half_dt, speed_limit)
            velocities[i, 0] = vx
            velocities[i, 1] = vy
            velocities[i, 2] = vz
            fastest = max(fastest, vx * vx + vy * vy + vz * vz)
            x = _wrapped(positions[i, 0] + dt * vx, box[0], periodic[0])
            y = _wrapped(positions[i, 1] + dt * vy, box[1], periodic[1])
            z = positions[i, 2] + dt * vz
            positions[i, 0] = x
            positions[i, 1] = y
            positions[i, 2] = z
            if not (x >= 0.0 and x <= box[0] and y >= 0.0 and y <= box[1] and z >= 0.0 and z <= box[2]):
                bad += 1
            if measured:
                dx = minimum_image(x - reference[i, 0], box[0], periodic[0])
                dy = minimum_image(y - reference[i, 1], box[1], periodic[1])
                dz = z - reference[i, 2]
                worst = max(worst, dx * dx + dy * dy + dz * dz)
        chunk_bad[chunk] = bad
        chunk_fastest[chunk] = fastest
        chunk_worst[chunk] = worst
    if measured:
        moved_sq = chunk_worst.max()
    elif measure_displacement:
        moved_sq = np.inf
    else:
        moved_sq = -1.0
    return chunk_bad.sum(), chunk_fastest.max(), moved_sq


@njit(cache=True, inline="always")
def _wrapped(x, length, periodic):
    """x wrapped into [0, length) on a periodic axis (one period at most), else x."""
    if periodic:
        if x >= length:
            x -= length
        elif x < 0.0:
            x += length
    return x
