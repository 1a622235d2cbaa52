"""Geometric multigrid on the structured operator, as the preconditioner of CG.

Levels are built by aggregating 2x2x2 blocks (each axis coarsened to ceil(n/2)
independently, so odd and non-cubic periodic grids work; aggregation as in Braess 1995,
Computing 55:379, and Vaněk, Mandel & Brezina 1996, Computing 56:179), with the coarse face
weight ``face_factor`` x the sum of the fine faces that cross it: 1 is the Galerkin product
P^T A P of piecewise-constant interpolation P, whose coarse correction is known to be too
small by about 2; 1/2 is the coarse rediscretisation that corrects it (CG iterations of a
warm 64^3 benchmark step: 0.4: 21, 0.5: 13, 0.6: 16, 0.7: 23, 1: 39). Sinks (absorb) are
summed, as in P^T A P. The V-cycle (Brandt 1977, Math Comp 31:333) uses two red-black
Gauss-Seidel sweeps before and the same sweeps in reverse order after the coarse correction, and
an exact (Cholesky) solve on the coarsest level, so it is a symmetric positive definite
preconditioner (two sweeps halve the CG iterations of one, 26 -> 13 per warm 64^3 step, and
cut the time by 20 to 45 % on 64^3 and 128^3; three give 9 iterations and no further gain).
The hierarchy holds only arrays derived from the operator it was built from: no state
between solves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from porofilm.nutrients import multigrid_kernels as kern

COARSEST_CELLS = 128
"""Coarsen until a level has at most this many cells (or every axis has length 1)."""

FACE_FACTOR = 0.5
"""Coarse face weight / sum of the crossing fine faces (see the module docstring)."""

PARALLEL_CELLS = 2**22
"""Levels with at least this many cells use the multi-threaded kernels (none up to 128^3:
on the shared 2-core machine the threaded kernels were no faster with the workqueue layer
and up to 10x slower with the OpenMP layer while other jobs ran)."""

SMOOTHING_SWEEPS = 2
"""Red-black Gauss-Seidel sweeps before and (reversed) after each coarse correction."""


@dataclass
class Level:
    """One grid level: face weights, absorb and diagonal (1/m^2, all of ``shape``)."""

    wx: np.ndarray
    wy: np.ndarray
    wz: np.ndarray
    absorb: np.ndarray
    diag: np.ndarray

    def __post_init__(self):
        self.shape = self.diag.shape
        self.wrap_x, self.wrap_y = kern._wraps(self.shape)
        self.parallel = self.diag.size >= PARALLEL_CELLS
        self.x = np.empty(self.shape)
        self.b = np.empty(self.shape)
        self.r = np.empty(self.shape)

    def residual(self, x, b, r):
        f = kern.residual_parallel if self.parallel else kern.residual_serial
        f(self.wx, self.wy, self.wz, self.diag, x, b, r)

    def apply(self, x, out):
        f = kern.apply_parallel if self.parallel else kern.apply_serial
        f(self.wx, self.wy, self.wz, self.diag, x, out)

    def smooth(self, x, b, forward: bool):
        f = kern.relax_colour_parallel if self.parallel else kern.relax_colour_serial
        args = (self.wx, self.wy, self.wz, self.diag, x, b)
        wrap = self.wrap_x or self.wrap_y
        if forward:
            f(*args, 0, self.wrap_x, self.wrap_y)
            f(*args, 1, self.wrap_x, self.wrap_y)
            if wrap:
                kern.relax_wrap_layers(*args, self.wrap_x, self.wrap_y, True)
        else:
            if wrap:
                kern.relax_wrap_layers(*args, self.wrap_x, self.wrap_y, False)
            f(*args, 1, self.wrap_x, self.wrap_y)
            f(*args, 0, self.wrap_x, self.wrap_y)


def coarse_level(fine: Level, face_factor: float = FACE_FACTOR) -> Level:
    """The 2x2x2-aggregated level below ``fine``."""
    shape = tuple((n + 1) // 2 for n in fine.shape)
    arrays = [np.zeros(shape) for _ in range(5)]
    kern.coarsen(fine.wx, fine.wy, fine.wz, fine.absorb, fine.diag, face_factor, *arrays)
    return Level(*arrays)


class CoarsestSolver:
    """Exact solve on the cells of a level that take part (dense Cholesky; a pseudo-inverse
    where the level is singular, e.g. a closed pore with no sink)."""

    def __init__(self, level: Level):
        self.index = np.full(level.shape, -1, dtype=np.int64)
        taking_part = level.diag != 0.0
        self.index[taking_part] = np.arange(int(taking_part.sum()))
        matrix = kern.dense_matrix(level.wx, level.wy, level.wz, level.diag, self.index)
        self.factor = None
        self.inverse = None
        self.values = np.zeros(matrix.shape[0])
        if matrix.shape[0] == 0:
            return
        try:
            factor = scipy.linalg.cho_factor(matrix, lower=True, check_finite=False)
            pivots = np.abs(np.diag(factor[0])) ** 2
            if pivots.min() > 1e-12 * pivots.max():
                self.factor = factor
        except np.linalg.LinAlgError:
            pass
        if self.factor is None:
            self.inverse = scipy.linalg.pinvh(matrix)

    def solve(self, b, x):
        if self.values.size == 0:
            x[...] = 0.0
            return
        kern.gather(b, self.index, self.values)
        if self.factor is not None:
            values = scipy.linalg.cho_solve(self.factor, self.values, check_finite=False)
        else:
            values = self.inverse @ self.values
        kern.scatter(values, self.index, x)


class Hierarchy:
    """Levels from ``finest`` down to at most COARSEST_CELLS cells, and the V-cycle."""

    def __init__(self, finest: Level, face_factor: float | None = None,
                 coarsest_cells: int | None = None):
        face_factor = FACE_FACTOR if face_factor is None else face_factor
        coarsest_cells = COARSEST_CELLS if coarsest_cells is None else coarsest_cells
        self.levels = [finest]
        while self.levels[-1].diag.size > coarsest_cells and max(self.levels[-1].shape) > 1:
            self.levels.append(coarse_level(self.levels[-1], face_factor))
        self.coarsest = CoarsestSolver(self.levels[-1])

    def vcycle(self, b: np.ndarray, x: np.ndarray) -> None:
        """x = M b, M the symmetric V-cycle preconditioner (x is overwritten)."""
        self._cycle(0, b, x)

    def _cycle(self, n, b, x):
        if n == len(self.levels) - 1:
            self.coarsest.solve(b, x)
            return
        level = self.levels[n]
        below = self.levels[n + 1]
        x[...] = 0.0
        for _ in range(SMOOTHING_SWEEPS):
            level.smooth(x, b, forward=True)
        level.residual(x, b, level.r)
        if level.parallel:
            kern.restrict_parallel(level.r, below.b)
        else:
            kern.restrict_serial(level.r, below.b)
        self._cycle(n + 1, below.b, below.x)
        if level.parallel:
            kern.prolong_add_parallel(below.x, level.diag, x)
        else:
            kern.prolong_add_serial(below.x, level.diag, x)
        for _ in range(SMOOTHING_SWEEPS):
            level.smooth(x, b, forward=False)


@dataclass(frozen=True)
class CGOutcome:
    iterations: int
    relative_residual: float


def preconditioned_cg(hierarchy: Hierarchy, b: np.ndarray, x: np.ndarray, relative_tolerance: float,
                      max_iterations: int) -> CGOutcome:
    """Solve A x = b (A = the finest level) by CG with the V-cycle, from x = 0, until
    ||b - A x||_2 <= relative_tolerance ||b||_2 or max_iterations. x (grid shape) is
    overwritten with the solution."""
    level = hierarchy.levels[0]
    x[...] = 0.0
    b_norm = np.sqrt(kern.dot(b, b))
    if b_norm == 0.0:
        return CGOutcome(0, 0.0)
    r = b.copy()
    z = np.empty_like(b)
    q = np.empty_like(b)
    hierarchy.vcycle(r, z)
    p = z.copy()
    rz = kern.dot(r, z)
    r_norm = b_norm
    iterations = 0
    while r_norm > relative_tolerance * b_norm and iterations < max_iterations:
        level.apply(p, q)
        pq = kern.dot(p, q)
        if pq <= 0.0:
            break
        alpha = rz / pq
        r_norm = np.sqrt(kern.cg_step(alpha, p, q, x, r))
        iterations += 1
        if r_norm <= relative_tolerance * b_norm:
            break
        hierarchy.vcycle(r, z)
        rz_new = kern.dot(r, z)
        kern.cg_direction(rz_new / rz, z, p)
        rz = rz_new
    return CGOutcome(iterations, r_norm / b_norm)
