"""Numba kernels that turn a closed triangle mesh into SDF samples on a grid.

Nodes sit at cell centres ((i + 1/2) h, (j + 1/2) h, (k + 1/2) h) of an (nx, ny, nz) grid,
x and y periodic. Inside/outside by the parity of crossings of a vertical ray per column;
exact distances to the triangles within a narrow band around each triangle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _closest_on_triangle(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection 5.1.5)."""
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        qx, qy, qz = ax, ay, az
    else:
        bpx, bpy, bpz = px - bx, py - by, pz - bz
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        cpx, cpy, cpz = px - cx, py - cy, pz - cz
        d5 = abx * cpx + aby * cpy + abz * cpz
        d6 = acx * cpx + acy * cpy + acz * cpz
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            qx, qy, qz = bx, by, bz
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            t = d1 / (d1 - d3)
            qx, qy, qz = ax + t * abx, ay + t * aby, az + t * abz
        elif d6 >= 0.0 and d5 <= d6:
            qx, qy, qz = cx, cy, cz
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            t = d2 / (d2 - d6)
            qx, qy, qz = ax + t * acx, ay + t * acy, az + t * acz
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
            qx, qy, qz = bx + t * (cx - bx), by + t * (cy - by), bz + t * (cz - bz)
        else:
            denom = 1.0 / (va + vb + vc)
            v = vb * denom
            w = vc * denom
            qx = ax + abx * v + acx * w
            qy = ay + aby * v + acy * w
            qz = az + abz * v + acz * w
    dx, dy, dz = px - qx, py - qy, pz - qz
    return dx * dx + dy * dy + dz * dz


@njit(cache=True)
def inside_by_ray_parity(triangles, shape, spacing):
    """Bool (nx, ny, nz): node inside the closed mesh ``triangles`` (m, 3, 3) lying in the
    box [0, nx h] x [0, ny h] x [0, nz h], by the parity of crossings of the vertical line
    through each node column."""
    nx, ny, nz = shape
    # a tiny offset of the columns keeps rays off shared edges and vertices
    jitter_x = 1.234567e-7 * spacing
    jitter_y = 2.345678e-7 * spacing
    count = np.zeros((nx, ny), dtype=np.int64)
    hits_z = np.empty(0)
    for sweep in range(2):
        if sweep == 1:
            offsets = np.zeros(nx * ny + 1, dtype=np.int64)
            for i in range(nx):
                for j in range(ny):
                    offsets[i * ny + j + 1] = offsets[i * ny + j] + count[i, j]
            hits_z = np.empty(offsets[-1])
            fill = np.zeros((nx, ny), dtype=np.int64)
        for t in range(triangles.shape[0]):
            ax, ay, az = triangles[t, 0, 0], triangles[t, 0, 1], triangles[t, 0, 2]
            bx, by, bz = triangles[t, 1, 0], triangles[t, 1, 1], triangles[t, 1, 2]
            cx, cy, cz = triangles[t, 2, 0], triangles[t, 2, 1], triangles[t, 2, 2]
            det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
            if det == 0.0:
                continue
            i_lo = int(math.floor((min(ax, bx, cx) - jitter_x) / spacing - 0.5))
            i_hi = int(math.ceil((max(ax, bx, cx) - jitter_x) / spacing - 0.5))
            j_lo = int(math.floor((min(ay, by, cy) - jitter_y) / spacing - 0.5))
            j_hi = int(math.ceil((max(ay, by, cy) - jitter_y) / spacing - 0.5))
            for i in range(max(i_lo, 0), min(i_hi, nx - 1) + 1):
                x = (i + 0.5) * spacing + jitter_x
                for j in range(max(j_lo, 0), min(j_hi, ny - 1) + 1):
                    y = (j + 0.5) * spacing + jitter_y
                    l1 = ((bx - x) * (cy - y) - (cx - x) * (by - y)) / det
                    l2 = ((cx - x) * (ay - y) - (ax - x) * (cy - y)) / det
                    l3 = 1.0 - l1 - l2
                    if l1 < 0.0 or l2 < 0.0 or l3 < 0.0:
                        continue
                    if sweep == 0:
                        count[i, j] += 1
                    else:
                        hits_z[offsets[i * ny + j] + fill[i, j]] = l1 * az + l2 * bz + l3 * cz
                        fill[i, j] += 1
    inside = np.zeros((nx, ny, nz), dtype=np.bool_)
    for i in range(nx):
        for j in range(ny):
            zs = np.sort(hits_z[offsets[i * ny + j]:offsets[i * ny + j + 1]])
            crossings = 0
            for k in range(nz):
                z = (k + 0.5) * spacing
                while crossings < zs.shape[0] and zs[crossings] < z:
                    crossings += 1
                inside[i, j, k] = crossings % 2 == 1
    return inside


@njit(cache=True)
def band_distance(triangles, shape, spacing, band):
    """Unsigned distance (nx, ny, nz) from nodes within ``band`` (m) of a triangle, +inf
    elsewhere; x and y periodic (node indices wrap, distances use the unwrapped position)."""
    nx, ny, nz = shape
    dist2 = np.full((nx, ny, nz), np.inf)
    for t in range(triangles.shape[0]):
        ax, ay, az = triangles[t, 0, 0], triangles[t, 0, 1], triangles[t, 0, 2]
        bx, by, bz = triangles[t, 1, 0], triangles[t, 1, 1], triangles[t, 1, 2]
        cx, cy, cz = triangles[t, 2, 0], triangles[t, 2, 1], triangles[t, 2, 2]
        i_lo = int(math.floor((min(ax, bx, cx) - band) / spacing - 0.5))
        i_hi = int(math.ceil((max(ax, bx, cx) + band) / spacing - 0.5))
        j_lo = int(math.floor((min(ay, by, cy) - band) / spacing - 0.5))
        j_hi = int(math.ceil((max(ay, by, cy) + band) / spacing - 0.5))
        k_lo = max(int(math.floor((min(az, bz, cz) - band) / spacing - 0.5)), 0)
        k_hi = min(int(math.ceil((max(az, bz, cz) + band) / spacing - 0.5)), nz - 1)
        for i in range(i_lo, i_hi + 1):
            x = (i + 0.5) * spacing
            ii = i % nx
            for j in range(j_lo, j_hi + 1):
                y = (j + 0.5) * spacing
                jj = j % ny
                for k in range(k_lo, k_hi + 1):
                    z = (k + 0.5) * spacing
                    d2 = _closest_on_triangle(x, y, z, ax, ay, az, bx, by, bz, cx, cy, cz)
                    if d2 < dist2[ii, jj, k]:
                        dist2[ii, jj, k] = d2
    out = np.sqrt(dist2)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if out[i, j, k] > band:
                    out[i, j, k] = np.inf
    return out
