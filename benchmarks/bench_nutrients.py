"""Time per biology-step nutrient solve on 30^3, 64^3 and 128^3 grids, for each mode.

The consumers fill the bottom quarter of a 50 um box with a random HET density
(0 to 60 kg/m^3). For the steady mode the cold figure is the first solve, from the uniform
initial field; the warm figure is the median over the next steps, each after the biomass
grew by 5 %, started from the previous field, which is what a run sees. Ratios are against
the uniform mode run in the same process; on 64^3 the previous steady solver (semi-smooth
Newton with pyamg smoothed-aggregation-preconditioned CG, kept below as a private
reference) is run on the same steps when pyamg is installed, and the last column then gives
its time over the multigrid solver's.
Usage: python benchmarks/bench_nutrients.py [sizes...]   (default 30 64 128)
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from porofilm.nutrients import NutrientGrid, NutrientParams, make_nutrient_field
from porofilm.nutrients.reaction import saturation, saturation_derivative
from porofilm.params import MonodParams

BASELINE_SIZE = 64


def biofilm(grid: NutrientGrid, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    het = np.zeros(grid.shape)
    depth = max(1, grid.shape[2] // 4)
    het[:, :, :depth] = 60.0 * rng.random(grid.shape[:2] + (depth,))
    return het


def timed(field, het, repeats):
    times, report = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        report = field.update(het, het > 0)
        times.append(time.perf_counter() - start)
    return statistics.median(times), report


class _PyamgSteady:
    """The previous steady solver (no solid, unit D factor): CSR operator on all cells,
    semi-smooth Newton, CG with a pyamg smoothed-aggregation hierarchy built once from the
    first matrix, block Gauss-Seidel between S and O. Reports like a NutrientReport."""

    def __init__(self, params: NutrientParams, grid: NutrientGrid, monod: MonodParams):
        import pyamg
        import scipy.sparse as sp

        self._pyamg = pyamg
        self.params, self.grid, self.monod = params, grid, monod
        shape = grid.shape
        cells = np.arange(grid.n_cells).reshape(shape)
        lhs, rhs = [], []
        for axis, periodic in ((0, True), (1, True), (2, False)):
            n = shape[axis]
            if n < 2:
                continue
            lhs.append(np.take(cells, np.arange(n - 1), axis=axis).ravel())
            rhs.append(np.take(cells, np.arange(1, n), axis=axis).ravel())
            if periodic:
                lhs.append(np.take(cells, [n - 1], axis=axis).ravel())
                rhs.append(np.take(cells, [0], axis=axis).ravel())
        lhs, rhs = np.concatenate(lhs), np.concatenate(rhs)
        n_cells = grid.n_cells
        weight = np.full(lhs.size, 1.0 / grid.spacing_m**2)
        self.supply = np.zeros(n_cells)
        self.supply[cells[:, :, -1].ravel()] = 2.0 / grid.spacing_m**2
        diagonal = np.zeros(n_cells)
        np.add.at(diagonal, lhs, weight)
        np.add.at(diagonal, rhs, weight)
        diagonal += self.supply
        matrix = sp.csr_matrix((np.concatenate([-weight, -weight, diagonal]),
                                (np.concatenate([lhs, rhs, np.arange(n_cells)]),
                                 np.concatenate([rhs, lhs, np.arange(n_cells)]))), shape=(n_cells, n_cells))
        matrix.sum_duplicates()
        matrix.sort_indices()
        self.matrix = matrix
        self._entry_rows = np.repeat(np.arange(n_cells), np.diff(matrix.indptr))
        self._diagonal_positions = np.flatnonzero(self._entry_rows == matrix.indices)
        self.diagonal = matrix.data[self._diagonal_positions].copy()
        self.hierarchy = None
        self.s = np.full(n_cells, params.initial_substrate_kg_m3)
        self.o = np.full(n_cells, params.initial_oxygen_kg_m3)

    def _jacobian(self, inactive, extra):
        import scipy.sparse as sp

        keep = inactive.astype(np.float64)
        data = self.matrix.data * keep[self._entry_rows] * keep[self.matrix.indices]
        data[self._diagonal_positions] += keep * extra + (1.0 - keep) * self.diagonal
        return sp.csr_matrix((data, self.matrix.indices, self.matrix.indptr), shape=self.matrix.shape)

    def _solve(self, conc, diffusion, bulk, capacity, ks):
        tol = self.params.steady_relative_residual
        supply = diffusion * bulk * self.supply
        supply_norm = float(np.sqrt(np.sum(supply * supply))) or 1.0
        scale = diffusion * self.diagonal

        def gap_of(c):
            factor = np.ones_like(c) if ks == 0.0 else saturation(c, ks)
            return diffusion * (self.matrix @ c) - supply + capacity * factor

        def merit(c, gap):
            r = np.minimum(scale * c, gap)
            return float(np.sqrt(np.sum(r * r))) / supply_norm

        gap = gap_of(conc)
        residual = merit(conc, gap)
        newton = linear = 0
        while residual >= tol and newton < self.params.steady_max_newton_iterations:
            active = scale * conc <= gap
            inactive = ~active
            step_active = np.where(active, -conc, 0.0)
            rhs = np.where(inactive, -gap - diffusion * (self.matrix @ step_active), step_active)
            jacobian = self._jacobian(inactive, capacity * saturation_derivative(conc, ks) / diffusion)
            rhs_unit = np.where(inactive, rhs / diffusion, self.diagonal * step_active)
            rhs_norm = float(np.sqrt(np.sum(rhs_unit * rhs_unit)))
            floor_eta = 0.1 * tol * supply_norm / diffusion / rhs_norm if rhs_norm > 0 else 1.0
            eta = min(1e-2, floor_eta) if ks == 0.0 else min(0.1, max(residual, floor_eta))
            if self.hierarchy is None:
                gs = ("gauss_seidel", {"sweep": "symmetric"})
                self.hierarchy = self._pyamg.smoothed_aggregation_solver(
                    self.matrix, symmetry="symmetric", max_coarse=500, presmoother=gs, postsmoother=gs)
            self.hierarchy.levels[0].A = jacobian
            history: list[float] = []
            step = self.hierarchy.solve(rhs_unit, x0=np.zeros_like(rhs_unit), tol=eta, maxiter=500,
                                        accel="cg", residuals=history)
            linear += max(len(history) - 1, 0)
            newton += 1
            fraction = 1.0
            while True:
                trial = np.maximum(conc + fraction * step, 0.0)
                trial_gap = gap_of(trial)
                trial_residual = merit(trial, trial_gap)
                if trial_residual < (1.0 - 1e-4 * fraction) * residual or fraction < 1e-3:
                    break
                fraction *= 0.5
            conc[...] = trial
            gap, residual = trial_gap, trial_residual
        conc[scale * conc <= gap] = 0.0
        np.maximum(conc, 0.0, out=conc)
        return newton, linear, residual

    def update(self, het, present):
        from threadpoolctl import threadpool_limits

        p, m = self.params, self.monod
        x = het.ravel()
        newton = linear = 0
        with threadpool_limits(limits=1, user_api="blas"):
            for _ in range(30):
                cap_s = m.substrate_per_growth * m.mu_max_per_s * saturation(self.o, m.ks_oxygen_kg_m3) * x
                ns, ls, rs = self._solve(self.s, p.diffusion_substrate_m2_s, p.bulk_substrate_kg_m3, cap_s,
                                         m.ks_substrate_kg_m3)
                cap_o = (m.oxygen_per_growth * m.mu_max_per_s * saturation(self.s, m.ks_substrate_kg_m3)
                         + m.maintenance_per_s) * x
                no, lo, ro = self._solve(self.o, p.diffusion_oxygen_m2_s, p.bulk_oxygen_kg_m3, cap_o,
                                         m.ks_oxygen_kg_m3)
                newton += ns + no
                linear += ls + lo
                if ns == 0 and no == 0:
                    break
        return _BaselineReport(newton, linear, max(rs, ro), float(self.s.mean()))


class _BaselineReport:
    def __init__(self, iterations, linear_iterations, residual, mean_substrate):
        self.iterations = iterations
        self.linear_iterations = linear_iterations
        self.residual = residual
        self.mean_substrate = mean_substrate
        self.substrate_imbalance = float("nan")


def steady_rows(field, het, repeats, label):
    cold = (label, "cold", *timed(field, het, 1))
    times, report = [], None
    for k in range(1, repeats + 1):
        grown = 1.05**k * het
        start = time.perf_counter()
        report = field.update(grown, grown > 0)
        times.append(time.perf_counter() - start)
    return [cold, (label, "warm", statistics.median(times), report)]


def main(sizes):
    monod = MonodParams()
    print(f"{'grid':>6} {'mode':>8} {'step':>5} {'median s':>10} {'x uniform':>10} "
          f"{'iters':>6} {'lin':>5} {'residual':>9} {'S in-out':>9} {'mean S':>9} {'pyamg/mg':>9}")
    for n in sizes:
        grid = NutrientGrid((n, n, n), 50e-6 / n)
        het = biofilm(grid)
        repeats = 3 if n <= 64 else 1
        base, _ = timed(make_nutrient_field(NutrientParams(mode="uniform"), grid, monod), het, repeats)
        rows = []
        # NUFEB's tau = 1e-4 s is unstable once h^2/(6 D_O) < 1e-4 s (finer than ~40^3 here)
        tau = min(1e-4, 0.99 * grid.spacing_m**2 / (6 * 2.3e-9))
        for mode in ("uniform", "linear", "nufeb"):
            field = make_nutrient_field(NutrientParams(mode=mode, pseudo_time_step_s=tau), grid, monod)
            field.update(het, het > 0)  # compile / warm up
            rows.append((mode, "warm", *timed(field, het, repeats)))
        steady = steady_rows(make_nutrient_field(NutrientParams(mode="steady"), grid, monod), het,
                             repeats, "steady")
        rows += steady
        baseline = []
        if n == BASELINE_SIZE:
            try:
                baseline = steady_rows(_PyamgSteady(NutrientParams(), grid, monod), het, repeats, "pyamg")
            except ImportError:
                print("(pyamg not installed: no baseline)")
        rows += baseline
        for mode, step, seconds, r in rows:
            ratio = ""
            if mode == "pyamg":
                mg_seconds = next(s for m, st, s, _ in steady if st == step)
                ratio = f"{seconds / mg_seconds:>9.1f}"
            print(f"{n:>5}^3 {mode:>8} {step:>5} {seconds:>10.4f} {seconds / max(base, 1e-9):>10.1f} "
                  f"{r.iterations:>6} {r.linear_iterations:>5} {r.residual:>9.1e} "
                  f"{r.substrate_imbalance:>9.1e} {r.mean_substrate:>9.2e} {ratio}")
        sys.stdout.flush()


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [30, 64, 128])
