"""Quasi-steady diffusion-reaction solver (porofilm default, SPEC section 7).

Per nutrient, on the fluid cells of the grid (finite volumes, cell-centred, spacing h):

  G(c) = A c - b + k f_K(c),   A c - b = -D lap c  (kg/m^3/s)

with face conductances D_face / h^2 between face-neighbouring fluid cells (periodic in x and
y, none across solid faces or the bottom wall), 2 D / h^2 to the bulk value at the top face
(the ghost 2 bulk - c), k >= 0 the uptake capacity (kg/m^3/s) and f_K(c) = c / (K + c) the
Monod factor (1 for c > 0 when K = 0). The discrete problem is the complementarity system

  c >= 0,  G(c) >= 0,  c G(c) = 0,

i.e. G = 0 where the nutrient remains and c = 0 in dry cells, whose uptake is then the inflow.
It is solved by semi-smooth Newton on min(d c, G(c)) = 0 (d = diag A), the primal-dual active
set method (Hintermüller, Ito & Kunisch 2002, SIAM J Optim 13:865), each Newton system by
conjugate gradients preconditioned with a smoothed-aggregation AMG hierarchy (pyamg; Vaněk,
Mandel & Brezina 1996) built once for the unit-D operator and reused across Newton steps,
both nutrients and biology steps (only its finest level takes the current Jacobian).
Substrate and oxygen are coupled through k and solved by block Gauss-Seidel until both meet
the residual ||min(d c, G)||_2 / ||b||_2 < tol.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyamg
import scipy.sparse as sp

from porofilm.nutrients.grid import NutrientGrid
from porofilm.nutrients.reaction import saturation, saturation_derivative


@dataclass(frozen=True)
class NewtonOutcome:
    """Result of one nutrient's Newton solve."""

    newton_iterations: int
    linear_iterations: int
    residual: float
    converged: bool


class FluidOperator:
    """The unit-D finite-volume operator on the fluid cells, with its AMG hierarchy.

    ``fluid`` (bool, grid.shape): cells that carry the nutrient. ``cell_factor`` (float,
    grid.shape) or None multiplies D cell-wise; faces take the harmonic mean of their two cells.
    Attributes: ``matrix`` (csr, n_fluid^2, 1/m^2), ``supply`` (n_fluid,, 1/m^2, the top-face
    coefficient 2 f / h^2), ``flat_index`` (n_fluid,) positions of fluid cells in C order.
    """

    def __init__(self, grid: NutrientGrid, fluid: np.ndarray, cell_factor: np.ndarray | None = None):
        self.grid = grid
        self.fluid = np.ascontiguousarray(fluid, dtype=bool)
        self.flat_index = np.flatnonzero(self.fluid.ravel())
        self.n_unknowns = self.flat_index.size
        self._numbering = np.full(grid.n_cells, -1, dtype=np.int64)
        self._numbering[self.flat_index] = np.arange(self.n_unknowns)
        self._rows, self._cols, self._faces_lhs, self._faces_rhs = self._face_pairs()
        self._top_cells = self._top_fluid_cells()
        self.hierarchy = None
        self.set_cell_factor(cell_factor)

    def _face_pairs(self):
        nx, ny, nz = self.grid.shape
        cells = np.arange(self.grid.n_cells).reshape(nx, ny, nz)
        lhs, rhs = [], []
        for axis, periodic in ((0, True), (1, True), (2, False)):
            n = self.grid.shape[axis]
            if n < 2:
                continue
            lower = np.take(cells, np.arange(n - 1), axis=axis)
            upper = np.take(cells, np.arange(1, n), axis=axis)
            lhs.append(lower.ravel())
            rhs.append(upper.ravel())
            if periodic:
                # the face between the last and the first layer (a second face when n = 2)
                lhs.append(np.take(cells, [n - 1], axis=axis).ravel())
                rhs.append(np.take(cells, [0], axis=axis).ravel())
        lhs = np.concatenate(lhs) if lhs else np.zeros(0, np.int64)
        rhs = np.concatenate(rhs) if rhs else np.zeros(0, np.int64)
        both_fluid = self.fluid.ravel()[lhs] & self.fluid.ravel()[rhs]
        lhs, rhs = lhs[both_fluid], rhs[both_fluid]
        rows = self._numbering[lhs]
        cols = self._numbering[rhs]
        return rows, cols, lhs, rhs

    def _top_fluid_cells(self) -> np.ndarray:
        nx, ny, nz = self.grid.shape
        top = np.zeros((nx, ny, nz), dtype=bool)
        top[:, :, nz - 1] = True
        return np.flatnonzero((top & self.fluid).ravel())

    def set_cell_factor(self, cell_factor: np.ndarray | None) -> None:
        """(Re)assemble the matrix for a cell-wise D factor; keeps the sparsity pattern."""
        h2 = self.grid.spacing_m**2
        n = self.n_unknowns
        if cell_factor is None:
            face = np.ones(self._rows.size)
            top_factor = np.ones(self._top_cells.size)
        else:
            f = np.asarray(cell_factor, dtype=np.float64).ravel()
            fl, fr = f[self._faces_lhs], f[self._faces_rhs]
            face = 2.0 * fl * fr / (fl + fr)
            top_factor = f[self._top_cells]
        weight = face / h2
        diagonal = np.zeros(n)
        np.add.at(diagonal, self._rows, weight)
        np.add.at(diagonal, self._cols, weight)
        supply = np.zeros(n)
        top_rows = self._numbering[self._top_cells]
        supply[top_rows] = 2.0 * top_factor / h2
        diagonal += supply
        rows = np.concatenate([self._rows, self._cols, np.arange(n)])
        cols = np.concatenate([self._cols, self._rows, np.arange(n)])
        data = np.concatenate([-weight, -weight, diagonal])
        matrix = sp.csr_matrix((data, (rows, cols)), shape=(n, n))
        matrix.sum_duplicates()
        matrix.sort_indices()
        self.matrix = matrix
        self.supply = supply
        self.top_rows = top_rows
        self.top_factor = top_factor
        self._entry_rows = np.repeat(np.arange(n), np.diff(matrix.indptr))
        self._diagonal_positions = np.flatnonzero(self._entry_rows == matrix.indices)
        self.diagonal = matrix.data[self._diagonal_positions].copy()

    def ensure_hierarchy(self) -> None:
        """Build the AMG hierarchy of the current matrix once."""
        if self.hierarchy is None and self.n_unknowns > 0:
            self.hierarchy = pyamg.smoothed_aggregation_solver(
                self.matrix,
                symmetry="symmetric",
                max_coarse=500,
                presmoother=("gauss_seidel", {"sweep": "symmetric"}),
                postsmoother=("gauss_seidel", {"sweep": "symmetric"}),
            )

    def masked_jacobian(self, inactive: np.ndarray, extra_diagonal: np.ndarray) -> sp.csr_matrix:
        """P_I (L + diag(extra)) P_I + P_A diag(L) with the matrix's sparsity (unit D, 1/m^2).

        Active rows keep L's diagonal (not 1) so that the system stays well scaled for AMG.
        """
        keep = inactive.astype(np.float64)
        data = self.matrix.data * keep[self._entry_rows] * keep[self.matrix.indices]
        data[self._diagonal_positions] += keep * extra_diagonal + (1.0 - keep) * self.diagonal
        return sp.csr_matrix((data, self.matrix.indices, self.matrix.indptr), shape=self.matrix.shape)


def _uptake_factor(conc: np.ndarray, half_saturation: float) -> np.ndarray:
    """f_K on c >= 0; for K = 0 the factor is 1 on c >= 0, so that a dry cell (c = 0) still
    demands k and the complementarity system caps its uptake at the inflow."""
    if half_saturation == 0.0:
        return np.ones_like(conc)
    return saturation(conc, half_saturation)


def solve_nutrient(
    operator: FluidOperator,
    conc: np.ndarray,
    diffusion: float,
    bulk: float,
    capacity: np.ndarray,
    half_saturation: float,
    relative_residual: float,
    max_newton: int,
) -> NewtonOutcome:
    """Solve c >= 0, G(c) >= 0, c G(c) = 0 in place on ``conc`` (n_fluid,, kg/m^3).

    ``capacity`` k (n_fluid,, kg/m^3/s) is the uptake at saturation; D (m^2/s), bulk (kg/m^3).
    Steps are damped by backtracking on ||min(d c, G(c))|| so that the Monod curvature near
    c = 0 cannot make the iteration cycle.
    """
    matrix = operator.matrix
    supply = diffusion * bulk * operator.supply
    supply_norm = float(np.sqrt(np.sum(supply * supply))) or 1.0
    scale = diffusion * operator.diagonal

    def gap_of(c):
        return diffusion * (matrix @ c) - supply + capacity * _uptake_factor(c, half_saturation)

    def merit(c, gap):
        r = np.minimum(scale * c, gap)
        return float(np.sqrt(np.sum(r * r))) / supply_norm

    gap = gap_of(conc)
    residual = merit(conc, gap)
    newton = 0
    linear = 0
    while residual >= relative_residual and newton < max_newton:
        active = scale * conc <= gap
        inactive = ~active
        step_active = np.where(active, -conc, 0.0)
        rhs = np.where(inactive, -gap - diffusion * (matrix @ step_active), step_active)
        extra = capacity * saturation_derivative(conc, half_saturation) / diffusion
        jacobian_unit = operator.masked_jacobian(inactive, extra)
        rhs_unit = np.where(inactive, rhs / diffusion, operator.diagonal * step_active)
        rhs_norm = float(np.sqrt(np.sum(rhs_unit * rhs_unit)))
        target = 0.1 * relative_residual * supply_norm / diffusion
        floor_eta = target / rhs_norm if rhs_norm > 0 else 1.0
        if half_saturation == 0.0:
            eta = min(1e-2, floor_eta)  # the active-set step needs an accurate linear solve
        else:
            eta = min(0.1, max(residual, floor_eta))  # inexact Newton (Eisenstat-Walker-like)
        operator.ensure_hierarchy()
        hierarchy = operator.hierarchy
        hierarchy.levels[0].A = jacobian_unit
        history: list[float] = []
        step = hierarchy.solve(
            rhs_unit, x0=np.zeros_like(rhs_unit), tol=eta, maxiter=500, accel="cg", residuals=history
        )
        linear += max(len(history) - 1, 0)
        newton += 1
        if half_saturation == 0.0:
            # constant demand: a linear complementarity problem with an M-matrix, for which
            # the undamped active-set step converges in finitely many steps
            trial = conc + step
            trial_gap = gap_of(trial)
            trial_residual = merit(trial, trial_gap)
        else:
            fraction = 1.0
            while True:
                trial = np.maximum(conc + fraction * step, 0.0)
                trial_gap = gap_of(trial)
                trial_residual = merit(trial, trial_gap)
                if trial_residual < (1.0 - 1e-4 * fraction) * residual or fraction < 1e-3:
                    break
                fraction *= 0.5
        conc[...] = trial
        gap = trial_gap
        residual = trial_residual
    # cells of the final dry set hold |c| <= residual / d: make them exactly dry
    conc[scale * conc <= gap] = 0.0
    np.maximum(conc, 0.0, out=conc)
    return NewtonOutcome(newton, linear, residual, residual < relative_residual)
