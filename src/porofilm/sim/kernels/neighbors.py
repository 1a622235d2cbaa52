"""Cell lists and Verlet neighbour lists (half: each pair once, CSR layout) for spheres in a box.

Axes x and y may be periodic (minimum image); z is always bounded by walls. A pair (i, j) is
listed when its centre distance is below ``radius[i] + radius[j] + reach`` where ``reach`` is
the interaction skin plus the Verlet skin (m), and, in a build with :class:`ListPruning`, when
it may act before the next build. Particles are expected sorted by cell so that each cell's
particles are contiguous; :func:`cell_keys` gives the key to sort by, :func:`cell_grid` the
cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from porofilm.sim.kernels.pair_ranges import ADHERES, may_act, stays_listed
from porofilm.sim.kernels.twin import for_kernel_threads, parallel_kernel


Z_SLICES_PER_CELL = 8
"""Cells are a cutoff wide in x and y and an eighth of one high. The z cells of a column are
contiguous in the sort, so a particle's candidates in a neighbour column are one range, the z
cells that cover the z interval its reach leaves there: slices this thin leave little slack at
the ends of the interval (a build at 10^5: 129 ns per particle, 136 with 4 slices, 146 with 2).
"""


def cell_grid(box: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """(cells per axis (3,) int64, cell size per axis (3,) m) for pairs closer than ``cutoff`` m.

    x and y cells are at least ``cutoff`` wide, z cells at least cutoff / Z_SLICES_PER_CELL high.
    """
    per_cutoff = np.array([1.0, 1.0, float(Z_SLICES_PER_CELL)])
    n_cells = np.maximum(1, np.floor(box / cutoff * per_cutoff)).astype(np.int64)
    return n_cells, box / n_cells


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


@njit(cache=True, inline="always")
def _scan_range(first, stop, xi, yi, zi, ri, positions, radius, box, periodic_x, periodic_y, out, found, last):
    """Append the j in first..stop-1 with |x_i - x_j| < ri + radius[j] to ``out`` from slot
    ``found`` on (slots past ``last`` all land on ``last``); returns the new ``found``."""
    for j in range(np.uint64(first), np.uint64(stop)):
        dx = minimum_image(xi - positions[j, 0], box[0], periodic_x)
        dy = minimum_image(yi - positions[j, 1], box[1], periodic_y)
        dz = zi - positions[j, 2]
        cut = ri + radius[j]
        # store unconditionally and advance only on a hit: ~1 in 10 candidates is one, too
        # irregular for the branch predictor
        out[min(found, last)] = j
        found += dx * dx + dy * dy + dz * dz < cut * cut
    return found


@njit(cache=True, inline="always")
def _pruned_row(i, first, stop, positions, radius, outer_radius, species, adhesion_cutoff, box, periodic, travel, out):
    """Keep, in order, the partners j in ``out[first:stop]`` of particle i that
    ``pair_ranges.stays_listed`` within ``travel`` (m), each with the ``pair_ranges.ADHERES``
    bit where the pair is within ``adhesion_cutoff[species_i, species_j]`` (m) now; returns (one
    past the last kept slot, how many of the row's pairs ``pair_ranges.may_act`` now)."""
    written = first
    acting = 0
    xi = positions[i, 0]
    yi = positions[i, 1]
    zi = positions[i, 2]
    for q in range(first, stop):
        j = out[q]
        dx = minimum_image(xi - positions[j, 0], box[0], periodic[0])
        dy = minimum_image(yi - positions[j, 1], box[1], periodic[1])
        dz = zi - positions[j, 2]
        dsq = dx * dx + dy * dy + dz * dz
        radius_sum = radius[i] + radius[j]
        outer_sum = outer_radius[i] + outer_radius[j]
        cutoff = adhesion_cutoff[species[i], species[j]]
        adheres = dsq < cutoff * cutoff
        out[written] = j | ADHERES if adheres else j
        written += stays_listed(dsq, radius_sum, outer_sum, adheres, travel)
        acting += np.int64(may_act(dsq, radius_sum, outer_sum, adheres))
    return written, acting


@njit(cache=True, inline="always")
def _gap(offset, below, above):
    """Distance (m) from a particle to the neighbour column at this offset along one axis, given
    its distances to its own column's lower and upper edges; 0 for the own column, or where
    offsets are not geometric (a periodic axis of fewer than 3 columns, offset code 2)."""
    if offset == -1:
        return below
    if offset == 1:
        return above
    return 0.0


@parallel_kernel()
def _scan_pairs(positions, radius, starts, n_cells, box, periodic, reach, counts, out, capacity, fills, prune,
                outer_radius, species, adhesion_cutoff, travel, acting):
    """For every particle i, the j > i within radius_i + radius_j + reach, column by column;
    with ``prune``, only those of them that stay listed (:func:`_pruned_row`), ``acting[t]``
    getting how many of block t's pairs may act now.

    Each (x, y) column's neighbour columns that come after it in the sort (the others hold only
    j < i) are found once. For particle i, a neighbour column at distance rho in x-y can hold
    partners only within dz = sqrt(c^2 - rho^2) of z_i, c = r_i + reach + max r_j: its candidates
    are the z cells that range covers, one contiguous range of the sort. Thread block t of
    T = len(fills) takes the t-th run of columns and writes its rows in order to
    out[t capacity:(t+1) capacity] (the last slot of each block is slack); ``fills[t]`` gets
    the number of pairs it kept, more than capacity - 1 if its block overflowed (a row is
    pruned right after its scan, so a block needs room for its kept pairs and one row's hits).
    Columns away from a periodic edge skip the minimum image: their candidates are at most two
    columns (<= L/2 once there are 4 columns) away, or out of reach either way when there are 3.
    """
    nx, ny, nz = n_cells[0], n_cells[1], n_cells[2]
    size_x = box[0] / nx
    size_y = box[1] / ny
    # z cells per metre: multiplying by it rounds differently from the division that sorted
    # the particles by at most an ulp, far inside the margin added to dz
    per_z = nz / box[2]
    lo_x, hi_x = _stencil_offsets(nx, periodic[0])
    lo_y, hi_y = _stencil_offsets(ny, periodic[1])
    geometric_x = not (periodic[0] and nx < 3)
    geometric_y = not (periodic[1] and ny < 3)
    largest = 0.0
    for i in range(positions.shape[0]):
        largest = max(largest, radius[i])
    # a margin far above the round-off of the bounds below, far below a cell
    margin = 1e-9 * (reach + 2.0 * largest)
    threads = fills.shape[0]
    columns = nx * ny
    for t in prange(threads):
        first_slot = t * capacity
        last_slot = first_slot + capacity - 1
        fill = first_slot
        block_acting = 0
        neighbour_bases = np.empty(9, dtype=np.int64)
        offset_x = np.empty(9, dtype=np.int64)
        offset_y = np.empty(9, dtype=np.int64)
        range_first = np.empty(9, dtype=np.int64)
        range_stop = np.empty(9, dtype=np.int64)
        for column in range(t * columns // threads, (t + 1) * columns // threads):
            c0 = column // ny
            c1 = column % ny
            if starts[column * nz] == starts[(column + 1) * nz]:
                continue
            n_neighbours = 0
            for a in range(lo_x, hi_x + 1):
                n0 = _neighbour_cell(c0 + a, nx, periodic[0])
                if n0 < 0:
                    continue
                for b in range(lo_y, hi_y + 1):
                    n1 = _neighbour_cell(c1 + b, ny, periodic[1])
                    if n1 >= 0 and n0 * ny + n1 >= column:
                        neighbour_bases[n_neighbours] = (n0 * ny + n1) * nz
                        offset_x[n_neighbours] = a if geometric_x else 2
                        offset_y[n_neighbours] = b if geometric_y else 2
                        n_neighbours += 1
            wrap_x = periodic[0] and (c0 == 0 or c0 == nx - 1)
            wrap_y = periodic[1] and (c1 == 0 or c1 == ny - 1)
            x_low = c0 * size_x
            y_low = c1 * size_y
            for i in range(starts[column * nz], starts[(column + 1) * nz]):
                xi = positions[i, 0]
                yi = positions[i, 1]
                zi = positions[i, 2]
                ri = radius[i] + reach
                reach_sq = (ri + largest) * (ri + largest)
                below_x = xi - x_low
                above_x = x_low + size_x - xi
                below_y = yi - y_low
                above_y = y_low + size_y - yi
                # all ranges first: their bounds are independent and overlap in the pipeline
                for m in range(n_neighbours):
                    gx = _gap(offset_x[m], below_x, above_x)
                    gy = _gap(offset_y[m], below_y, above_y)
                    dz = math.sqrt(max(reach_sq - gx * gx - gy * gy, 0.0)) + margin
                    low = min(int(max(zi - dz, 0.0) * per_z), nz - 1)
                    high = min(int(min(zi + dz, box[2]) * per_z), nz - 1)
                    base = neighbour_bases[m]
                    range_first[m] = max(starts[base + low], i + 1)
                    range_stop[m] = starts[base + high + 1]
                found = fill
                for m in range(n_neighbours):
                    found = _scan_range(range_first[m], range_stop[m], xi, yi, zi, ri, positions, radius, box,
                                        wrap_x, wrap_y, out, found, last_slot)
                # past the last slot the row's hits were not all stored: the block is run again
                if prune and found <= last_slot:
                    found, row_acting = _pruned_row(i, fill, found, positions, radius, outer_radius, species,
                                                    adhesion_cutoff, box, periodic, travel, out)
                    block_acting += row_acting
                counts[i] = found - fill
                fill = found
        fills[t] = fill - first_slot
        acting[t] = block_acting


@njit(cache=True)
def close_block_gaps(out, capacity, fills, width):
    """Move block t of the flat ``out`` (its ``fills[t]`` rows of ``width`` items from row t
    ``capacity`` on, as :func:`fill_in_blocks` leaves them) to follow block t - 1; returns the
    rows in all."""
    end = width * fills[0]
    for t in range(1, fills.shape[0]):
        source = width * t * capacity
        for k in range(width * fills[t]):
            out[end + k] = out[source + k]
        end += width * fills[t]
    return end // width


def fill_in_blocks(fill, reserve, blocks: int, expected_rows: float) -> tuple[int, np.ndarray]:
    """Run a kernel whose ``blocks`` blocks each write their rows into a stretch of its own of
    one buffer, with room enough: ``reserve(rows)`` makes the buffer hold at least that many
    rows, ``fill(capacity, fills)`` runs the kernel with ``capacity`` rows per block, writing
    ``fills[t]``, the rows block t found (more than capacity - 1 if it overflowed). The first
    capacity leaves a quarter more than ``expected_rows`` over the blocks and a slack of 64; an
    overflow is run again with a quarter more than its widest block. Returns (capacity, fills)
    for :func:`close_block_gaps`."""
    fills = np.zeros(blocks, dtype=np.int64)
    capacity = int(1.25 * expected_rows / blocks) + 64
    while True:
        reserve(blocks * capacity)
        fill(capacity, fills)
        widest_block = int(fills.max())
        if widest_block < capacity:
            return capacity, fills
        capacity = int(1.25 * widest_block) + 64


@dataclass(frozen=True)
class ListPruning:
    """What a build needs to mark the adhesion pairs and keep only the pairs that may act before
    the next build (``pair_ranges.stays_listed``).

    ``species`` (>= count,) int8 (HET 0, EPS 1); ``outer_radius`` (>= count,) m; a pair adheres
    until the next build when its centres are closer than ``adhesion_cutoff[species_i,
    species_j]`` ((2, 2) m) at the build: NUFEB's fix epsadh takes its pairs from a neighbour
    list with that cutoff per type pair and keeps them, however far they move, until the list is
    rebuilt, and a pair that comes closer in between waits for the next build. ``travel`` (m):
    how much closer a pair may come before the next build (the Verlet skin: no particle moves
    half of it in between).
    """

    species: np.ndarray
    outer_radius: np.ndarray
    adhesion_cutoff: np.ndarray
    travel: float


_NO_PRUNING = (np.zeros(0, dtype=np.int8), np.zeros((2, 2)), 0.0)


class NeighbourListBuilder:
    """Builds half neighbour lists in CSR form into buffers it keeps from build to build.

    The neighbours j > i of i are ``indices[offsets[i]:offsets[i+1]]``. A list is written straight
    into its final array, each thread block into its own stretch, and the stretches are then
    closed up: no per-particle table, and at 10^6 particles no fresh 100 MB to page in per build.
    The arrays returned by :meth:`build` are views of the buffers, valid until the next build.
    After a pruned build, ``acting_pairs`` holds how many of its pairs ``pair_ranges.may_act``.
    """

    def __init__(self):
        self._out = np.zeros(0, dtype=np.uint32)
        self._counts = np.zeros(0, dtype=np.int64)
        self._offsets = np.zeros(1, dtype=np.int64)
        self._pairs_per_particle = 16.0
        self.acting_pairs = 0

    def build(
        self, positions, radius, starts, n_cells, box, periodic, reach, pruning: ListPruning | None = None
    ):
        """(offsets (count+1,) int64, indices (n_pairs,) uint32) for pairs within
        r_i + r_j + reach (m); with ``pruning``, only those that stay listed, adhesion pairs
        marked with ``pair_ranges.ADHERES``.

        positions (count, 3) m sorted by cell; radius (count,) m; starts from
        :func:`cell_starts`; n_cells (3,) int64 from :func:`cell_grid` (or coarser); box (3,) m;
        periodic (3,) bool. Indices are unsigned, so that kernels index with them without
        numba's negative-index wraparound. The order of each row is fixed by the positions alone,
        so a rebuilt list sums forces in the same order.
        """
        count = positions.shape[0]
        if self._counts.shape[0] < count:
            self._counts = np.zeros(2 * count, dtype=np.int64)
            self._offsets = np.zeros(2 * count + 1, dtype=np.int64)
        counts = self._counts[:count]
        if pruning is None:
            outer_radius, (species, adhesion_cutoff, travel) = radius, _NO_PRUNING
        else:
            outer_radius, species = pruning.outer_radius, pruning.species
            adhesion_cutoff, travel = pruning.adhesion_cutoff, pruning.travel
        acting = np.zeros(numba.get_num_threads(), dtype=np.int64)

        def reserve(rows):
            if self._out.shape[0] < rows:
                self._out = np.empty(rows, dtype=np.uint32)

        def fill(capacity, fills):
            for_kernel_threads(_scan_pairs)(positions, radius, starts, n_cells, box, periodic, reach, counts,
                                            self._out, capacity, fills, pruning is not None, outer_radius, species,
                                            adhesion_cutoff, travel, acting)

        capacity, fills = fill_in_blocks(fill, reserve, acting.shape[0], self._pairs_per_particle * count)
        self.acting_pairs = int(acting.sum())
        total = close_block_gaps(self._out, capacity, fills, 1)
        self._pairs_per_particle = max(total / max(count, 1), 1.0)
        offsets = self._offsets[: count + 1]
        offsets[0] = 0
        np.cumsum(counts, out=offsets[1:])
        return offsets, self._out[:total]


def build_neighbour_list(positions, radius, starts, n_cells, box, periodic, reach, pruning=None):
    """:meth:`NeighbourListBuilder.build` once, into arrays of its own."""
    offsets, indices = NeighbourListBuilder().build(positions, radius, starts, n_cells, box, periodic, reach, pruning)
    return offsets.copy(), indices.copy()
