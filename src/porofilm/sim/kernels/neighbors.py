"""Cell lists and Verlet neighbour lists (half: each pair once, CSR layout) for spheres in a box.

Axes x and y may be periodic (minimum image); z is always bounded by walls. A pair (i, j) is
listed when its centre distance is below ``radius[i] + radius[j] + reach`` where ``reach`` is
the interaction skin plus the Verlet skin (m). Particles are expected sorted by cell so that each
cell's particles are contiguous; :func:`cell_keys` gives the key to sort by.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True)
def cell_keys(positions, count, cell_size, n_cells):
    """Linear cell index (x major, z minor) of each live particle; shape (count,) int64."""
    keys = np.empty(count, dtype=np.int64)
    for i in range(count):
        c0 = int(positions[i, 0] / cell_size[0])
        c1 = int(positions[i, 1] / cell_size[1])
        c2 = int(positions[i, 2] / cell_size[2])
        c0 = min(max(c0, 0), n_cells[0] - 1)
        c1 = min(max(c1, 0), n_cells[1] - 1)
        c2 = min(max(c2, 0), n_cells[2] - 1)
        keys[i] = (c0 * n_cells[1] + c1) * n_cells[2] + c2
    return keys


@njit(cache=True)
def cell_starts(sorted_keys, total_cells):
    """CSR offsets: particles of cell c are rows starts[c]:starts[c+1]; shape (total_cells+1,)."""
    starts = np.zeros(total_cells + 1, dtype=np.int64)
    for i in range(sorted_keys.shape[0]):
        starts[sorted_keys[i] + 1] += 1
    for c in range(total_cells):
        starts[c + 1] += starts[c]
    return starts


@njit(cache=True, inline="always")
def _stencil_offsets(n, periodic):
    """First and last cell offset (inclusive) to visit along an axis of n cells.

    Periodic axes with fewer than 3 cells visit each distinct cell once (offsets 0..n-1);
    otherwise -1..1, out-of-range cells of a walled axis being skipped by the caller.
    """
    if periodic and n < 3:
        return 0, n - 1
    return -1, 1


@njit(cache=True, inline="always")
def _neighbour_cell(c, n, periodic):
    """Cell index c on an axis of n cells, wrapped if periodic; -1 if outside a walled axis."""
    if periodic:
        return c % n
    return c if 0 <= c < n else -1


@njit(cache=True, inline="always")
def minimum_image(d, length, periodic):
    """Shortest periodic image of a coordinate difference d along an axis of this length."""
    if periodic:
        if d > 0.5 * length:
            d -= length
        elif d < -0.5 * length:
            d += length
    return d


@njit(cache=True, parallel=True)
def _scan_pairs(positions, radius, starts, n_cells, box, periodic, reach, counts, table):
    """For every particle i, the j > i within radius_i + radius_j + reach, cell by cell."""
    width = table.shape[1]
    nx, ny, nz = n_cells[0], n_cells[1], n_cells[2]
    lo_x, hi_x = _stencil_offsets(nx, periodic[0])
    lo_y, hi_y = _stencil_offsets(ny, periodic[1])
    for cell in prange(nx * ny * nz):
        if starts[cell] == starts[cell + 1]:
            continue
        c2 = cell % nz
        c1 = (cell // nz) % ny
        c0 = cell // (nz * ny)
        for i in range(starts[cell], starts[cell + 1]):
            xi = positions[i, 0]
            yi = positions[i, 1]
            zi = positions[i, 2]
            ri = radius[i] + reach
            found = 0
            for a in range(lo_x, hi_x + 1):
                n0 = _neighbour_cell(c0 + a, nx, periodic[0])
                if n0 < 0:
                    continue
                for b in range(lo_y, hi_y + 1):
                    n1 = _neighbour_cell(c1 + b, ny, periodic[1])
                    if n1 < 0:
                        continue
                    # the z-neighbour cells of one (x, y) column are contiguous in the sort
                    column = (n0 * ny + n1) * nz
                    first = starts[column + max(c2 - 1, 0)]
                    last = starts[column + min(c2 + 1, nz - 1) + 1]
                    for j in range(np.uint64(max(first, i + 1)), np.uint64(last)):
                        dx = minimum_image(xi - positions[j, 0], box[0], periodic[0])
                        dy = minimum_image(yi - positions[j, 1], box[1], periodic[1])
                        dz = zi - positions[j, 2]
                        cut = ri + radius[j]
                        if dx * dx + dy * dy + dz * dz < cut * cut:
                            if found < width:
                                table[i, found] = j
                            found += 1
            counts[i] = found


@njit(cache=True, parallel=True)
def _compress(table, counts, offsets, indices):
    for i in prange(counts.shape[0]):
        base = offsets[i]
        for q in range(counts[i]):
            indices[base + q] = table[i, q]


def build_neighbour_list(positions, radius, keys, starts, n_cells, box, periodic, reach, width_hint=32):
    """Half neighbour list in CSR form: the neighbours j > i of i are indices[offsets[i]:offsets[i+1]].

    positions (count, 3) m sorted by cell; radius (count,) m; keys (count,) sorted cell keys;
    starts from :func:`cell_starts`; n_cells (3,) int64; box (3,) m; periodic (3,) bool.
    Returns (offsets (count+1,) int64, indices (n_pairs,) uint32; unsigned, so that kernels index
    with them without numba's negative-index wraparound). One pass over the cells fills a
    table of ``width_hint`` columns (repeated wider if some particle has more neighbours). The
    order of each row is fixed by the positions alone, so a rebuilt list sums forces in the same
    order.
    """
    count = keys.shape[0]
    counts = np.zeros(count, dtype=np.int64)
    width = max(int(width_hint), 1)
    while True:
        table = np.empty((count, width), dtype=np.uint32)
        _scan_pairs(positions, radius, starts, n_cells, box, periodic, reach, counts, table)
        widest = int(counts.max(initial=0))
        if widest <= width:
            break
        width = widest + 8
    offsets = np.zeros(count + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    indices = np.empty(offsets[-1], dtype=np.uint32)
    _compress(table, counts, offsets, indices)
    return offsets, indices
