"""Parallel kernels and their one-thread twins (kernels.twin) give the same bits."""

import numba
import numpy as np

from porofilm.sim.kernels import forces as fk
from porofilm.cpu import usable_threads
from porofilm.sim.kernels.neighbors import (
    ListPruning, NeighbourListBuilder, build_neighbour_list, cell_grid, cell_keys, cell_starts,
)
from porofilm.sim.kernels.permute import gather_particles
from porofilm.sim.kernels.twin import for_kernel_threads, kernel_for


def test_for_kernel_threads_picks_the_twin_on_one_thread():
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert for_kernel_threads(fk.binding_masses) is fk.binding_masses.one_thread
        if numba.config.NUMBA_NUM_THREADS > 1:
            numba.set_num_threads(2)
            assert for_kernel_threads(fk.binding_masses) is fk.binding_masses
    finally:
        numba.set_num_threads(before)
    assert kernel_for(fk.particle_forces, 1) is fk.particle_forces.one_thread
    assert kernel_for(fk.particle_forces, 3) is fk.particle_forces


def test_the_pruned_list_and_the_re_sort_of_a_twin_equal_the_parallel_kernels(rng=np.random.default_rng(5)):
    n, side = 2500, 12e-6
    box = np.array([side, side, side])
    periodic = np.array([True, True, False])
    positions = rng.uniform(0.0, side, (n, 3))
    radius = rng.uniform(0.4e-6, 0.7e-6, n)
    n_cells, sizes = cell_grid(box, 2 * radius.max() + 0.7e-6)
    keys = cell_keys(positions, n, sizes, n_cells)
    order = np.argsort(keys, kind="stable")
    positions, radius, keys = positions[order], radius[order], keys[order]
    starts = cell_starts(keys, int(np.prod(n_cells)))
    every = build_neighbour_list(positions, radius, starts, n_cells, box, periodic, 0.7e-6)
    species = (rng.random(n) < 0.4).astype(np.int8)
    pruning = ListPruning(species, 1.2 * radius, np.array([[1.5e-6, 1.2e-6], [1.2e-6, 0.0]]), 0.5e-6)
    results = []
    before = numba.get_num_threads()
    try:
        # the one-thread twin, then the parallel scan in as many blocks as there are threads
        for threads in sorted({1, usable_threads()}):
            numba.set_num_threads(threads)
            builder = NeighbourListBuilder()
            offsets, indices = builder.build(positions, radius, starts, n_cells, box, periodic, 0.7e-6, pruning)
            results.append((offsets.copy(), indices.copy(), builder.acting_pairs))
    finally:
        numba.set_num_threads(before)
    assert 0 < len(results[0][1]) < len(every[1]) and 0 < results[0][2] == results[-1][2]
    assert np.array_equal(results[0][0], results[-1][0]) and np.array_equal(results[0][1], results[-1][1])

    permutation = rng.permutation(n)
    arrays = [rng.random((n, 3)), rng.random((n, 3)), rng.random((n, 3)), rng.random((n, 2, 3)),
              species, rng.random(n), rng.random(n), rng.random(n), rng.random(n), np.arange(n, dtype=np.int64)]
    gathered = []
    for kernel in (gather_particles, gather_particles.one_thread):
        targets = [np.empty_like(a) for a in arrays]
        kernel(permutation, *arrays, *targets)
        gathered.append(targets)
    for parallel, twin, source in zip(*gathered, arrays):
        assert np.array_equal(parallel, source[permutation]) and np.array_equal(twin, parallel)
