"""Velocity Verlet with a displacement cap (LAMMPS fix nve/limit), SPEC section 6."""

from __future__ import annotations

import math

from numba import njit, prange


@njit(cache=True, parallel=True)
def half_kick(velocities, forces, mass, count, half_dt, speed_limit):
    """v += half_dt f / m, then rescale v so that |v| <= speed_limit (m/s)."""
    limit_sq = speed_limit * speed_limit
    for i in prange(count):
        inv_m = half_dt / mass[i]
        vx = velocities[i, 0] + forces[i, 0] * inv_m
        vy = velocities[i, 1] + forces[i, 1] * inv_m
        vz = velocities[i, 2] + forces[i, 2] * inv_m
        vsq = vx * vx + vy * vy + vz * vz
        if vsq > limit_sq:
            scale = speed_limit / math.sqrt(vsq)
            vx *= scale
            vy *= scale
            vz *= scale
        velocities[i, 0] = vx
        velocities[i, 1] = vy
        velocities[i, 2] = vz


@njit(cache=True, parallel=True)
def drift(positions, velocities, count, dt, box, periodic):
    """x += dt v, wrapping periodic axes into [0, L). Returns the number of bad particles.

    A particle is bad when a coordinate is not finite or its centre left [0, L_z] (through a
    z wall) or [0, L] on a walled x or y axis.
    """
    bad = 0
    for i in prange(count):
        for axis in range(3):
            x = positions[i, axis] + dt * velocities[i, axis]
            length = box[axis]
            if axis < 2 and periodic[axis]:
                if x >= length:
                    x -= length
                elif x < 0.0:
                    x += length
            positions[i, axis] = x
            if not (x >= 0.0 and x <= length):
                bad += 1
    return bad
