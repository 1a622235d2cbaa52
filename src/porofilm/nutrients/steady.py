"""Quasi-steady diffusion-reaction solver (porofilm default, SPEC section 7).

Per nutrient, on the fluid cells of the grid (finite volumes, cell-centred, spacing h):

  G(c) = D L c - b + k f_K(c),   D L c - b = -D lap c  (kg/m^3/s)

with face conductances D_face / h^2 between face-neighbouring fluid cells (periodic in x and
y, none across solid faces or the bottom wall), 2 D / h^2 to the bulk value at the top face
(the ghost 2 bulk - c), k >= 0 the uptake capacity (kg/m^3/s) and f_K(c) = c / (K + c) the
Monod factor (1 for c > 0 when K = 0). The discrete problem is the complementarity system

  c >= 0,  G(c) >= 0,  c G(c) = 0,

i.e. G = 0 where the nutrient remains and c = 0 in dry cells, whose uptake is then the inflow.
It is solved by semi-smooth Newton on min(d c, G(c)) = 0 (d = D diag L), the primal-dual
active set method (Hintermüller, Ito & Kunisch 2002, SIAM J Optim 13:865). Each Newton
system (faces touching dry cells dropped, dry cells keeping their diagonal) is solved by
conjugate gradients preconditioned with a geometric multigrid V-cycle on the structured
grid (:mod:`porofilm.nutrients.multigrid`), whose hierarchy is rebuilt from that Newton
matrix: the solver keeps no state besides the fields, so a restored run is bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from porofilm.nutrients import multigrid_kernels as mg_kern
from porofilm.nutrients import newton_kernels as newton_kern
from porofilm.nutrients.grid import NutrientGrid
from porofilm.nutrients.multigrid import (
    PARALLEL_CELLS,
    Hierarchy,
    Level,
    preconditioned_cg,
)

_MAX_CG_ITERATIONS = 500


@dataclass(frozen=True)
class NewtonOutcome:
    """Result of one nutrient's Newton solve."""

    newton_iterations: int
    linear_iterations: int
    residual: float
    converged: bool


def _harmonic(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    total = a + b
    return np.divide(2.0 * a * b, total, out=np.zeros_like(total), where=total > 0)


class StructuredOperator:
    """The unit-D finite-volume operator L on the full grid (1/m^2).

    ``fluid`` (bool, grid.shape): cells that carry the nutrient. ``cell_factor`` (float,
    grid.shape) or None multiplies D cell-wise; faces take the harmonic mean of their two
    cells and the top face the top cell's factor. Attributes (float64, grid.shape): ``wx``,
    ``wy``, ``wz`` face weights as in :mod:`porofilm.nutrients.multigrid_kernels`
    (``wz[:, :, -1]`` = 2 f / h^2, the top-face weight), ``diag`` (0 on non-fluid cells).
    """

    def __init__(self, grid: NutrientGrid, fluid: np.ndarray, cell_factor: np.ndarray | None = None):
        self.grid = grid
        self.fluid = np.ascontiguousarray(fluid, dtype=bool)
        self.set_cell_factor(cell_factor)

    def set_cell_factor(self, cell_factor: np.ndarray | None) -> None:
        """(Re)compute the face weights for a cell-wise D factor (None = 1)."""
        h2 = self.grid.spacing_m**2
        fluid = self.fluid
        f = np.where(fluid, 1.0 if cell_factor is None else np.asarray(cell_factor, dtype=np.float64), 0.0)
        weights = []
        for axis in (0, 1):
            if fluid.shape[axis] < 2:
                weights.append(np.zeros(fluid.shape))
            else:
                weights.append(_harmonic(f, np.roll(f, -1, axis=axis)) / h2)
        wz = np.zeros(fluid.shape)
        wz[:, :, :-1] = _harmonic(f[:, :, :-1], f[:, :, 1:]) / h2
        wz[:, :, -1] = 2.0 * f[:, :, -1] / h2
        wx, wy = weights
        diag = wx + np.roll(wx, 1, axis=0) + wy + np.roll(wy, 1, axis=1) + wz
        diag[:, :, 1:] += wz[:, :, :-1]
        diag[~fluid] = 0.0
        self.wx, self.wy, self.wz = (np.ascontiguousarray(w) for w in (wx, wy, wz))
        self.diag = np.ascontiguousarray(diag)
        self.top_factor = f[:, :, -1].copy()

    @property
    def top_weight(self) -> np.ndarray:
        """2 f / h^2 on the top layer (nx, ny), 0 on solid top cells (1/m^2)."""
        return self.wz[:, :, -1]

    def apply(self, c: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """L c (grid.shape, c in kg/m^3 -> kg/m^5), the top ghost taken as 0."""
        out = np.empty_like(c) if out is None else out
        kernel = mg_kern.apply_parallel if c.size >= PARALLEL_CELLS else mg_kern.apply_serial
        kernel(self.wx, self.wy, self.wz, self.diag, c, out)
        return out


class _NewtonWork:
    """Scratch arrays of one Newton solve (grid.shape)."""

    def __init__(self, shape):
        for name in ("gap", "trial", "trial_gap", "step", "step_active", "l_step_active", "extra", "rhs"):
            setattr(self, name, np.empty(shape))
        self.inactive = np.empty(shape, dtype=bool)
        self.jacobian = [np.empty(shape) for _ in range(5)]


def solve_nutrient(
    operator: StructuredOperator,
    conc: np.ndarray,
    diffusion: float,
    bulk: float,
    capacity: np.ndarray,
    half_saturation: float,
    relative_residual: float,
    max_newton: int,
) -> NewtonOutcome:
    """Solve c >= 0, G(c) >= 0, c G(c) = 0 in place on ``conc`` (grid.shape, kg/m^3; the
    values on non-fluid cells are set to 0).

    ``capacity`` k (grid.shape, kg/m^3/s) is the uptake at saturation; D (m^2/s), bulk
    (kg/m^3). Steps are damped by backtracking on ||min(d c, G(c))|| so that the Monod
    curvature near c = 0 cannot make the iteration cycle. The residual reported is
    ||min(d c, G(c))||_2 / ||b||_2, b = D bulk (top-face weight).
    """
    op = operator
    L = (op.wx, op.wy, op.wz, op.diag)
    capacity = np.ascontiguousarray(capacity, dtype=np.float64)
    conc[op.diag == 0.0] = 0.0
    supply_norm = diffusion * bulk * float(np.sqrt(np.sum(op.top_weight**2))) or 1.0
    work = _NewtonWork(conc.shape)

    def merit_of(c, gap):
        total = newton_kern.gap_and_merit(*L, c, diffusion, bulk, capacity, half_saturation, gap)
        return float(np.sqrt(total)) / supply_norm

    gap = work.gap
    residual = merit_of(conc, gap)
    newton = 0
    linear = 0
    while residual >= relative_residual and newton < max_newton:
        newton_kern.active_set(op.diag, conc, gap, diffusion, capacity, half_saturation,
                               work.inactive, work.step_active, work.extra)
        op.apply(work.step_active, work.l_step_active)
        newton_kern.newton_rhs(op.diag, work.inactive, gap, work.l_step_active, work.step_active,
                               diffusion, work.rhs)
        rhs_norm = float(np.sqrt(mg_kern.dot(work.rhs, work.rhs)))
        target = 0.1 * relative_residual * supply_norm / diffusion
        floor_eta = target / rhs_norm if rhs_norm > 0 else 1.0
        if half_saturation == 0.0:
            eta = min(1e-2, floor_eta)  # the active-set step needs an accurate linear solve
        else:
            eta = min(0.1, max(residual, floor_eta))  # inexact Newton (Eisenstat-Walker-like)
        wx, wy, wz, absorb, diag = work.jacobian
        mg_kern.masked_jacobian(*L, work.inactive, work.extra, wx, wy, wz, absorb, diag)
        hierarchy = Hierarchy(Level(wx, wy, wz, absorb, diag))
        outcome = preconditioned_cg(hierarchy, work.rhs, work.step, eta, _MAX_CG_ITERATIONS)
        linear += outcome.iterations
        newton += 1
        if half_saturation == 0.0:
            # constant demand: a linear complementarity problem with an M-matrix, for which
            # the undamped active-set step converges in finitely many steps
            newton_kern.trial_point(op.diag, conc, work.step, 1.0, False, work.trial)
            trial_residual = merit_of(work.trial, work.trial_gap)
        else:
            fraction = 1.0
            while True:
                newton_kern.trial_point(op.diag, conc, work.step, fraction, True, work.trial)
                trial_residual = merit_of(work.trial, work.trial_gap)
                if trial_residual < (1.0 - 1e-4 * fraction) * residual or fraction < 1e-3:
                    break
                fraction *= 0.5
        conc[...] = work.trial
        work.gap, work.trial_gap = work.trial_gap, work.gap
        gap = work.gap
        residual = trial_residual
    # cells of the final dry set hold |c| <= residual / d: make them exactly dry
    newton_kern.make_dry_exact(op.diag, conc, gap, diffusion)
    return NewtonOutcome(newton, linear, residual, residual < relative_residual)
