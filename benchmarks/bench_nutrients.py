"""Time per biology-step nutrient solve on 30^3, 64^3 and 128^3 grids, for each mode.

The consumers fill the bottom quarter of a 50 um box with a random HET density
(0 to 60 kg/m^3). For the steady mode the first (cold) solve builds the AMG hierarchy;
the warm figure is the next step after the biomass grew by 5 %, started from the previous
field, which is what a run sees. Ratios are against the uniform mode run in the same process.
Usage: python benchmarks/bench_nutrients.py [sizes...]   (default 30 64 128)
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from porofilm.nutrients import NutrientGrid, NutrientParams, make_nutrient_field
from porofilm.params import MonodParams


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


def main(sizes):
    monod = MonodParams()
    print(f"{'grid':>6} {'mode':>8} {'step':>5} {'median s':>10} {'x uniform':>10} "
          f"{'iters':>6} {'lin':>5} {'residual':>9} {'S in-out':>9} {'mean S':>9}")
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
        field = make_nutrient_field(NutrientParams(mode="steady"), grid, monod)
        rows.append(("steady", "cold", *timed(field, het, 1)))
        grown = [1.05**k * het for k in range(1, repeats + 1)]
        times, report = [], None
        for h in grown:
            start = time.perf_counter()
            report = field.update(h, h > 0)
            times.append(time.perf_counter() - start)
        rows.append(("steady", "warm", statistics.median(times), report))
        for mode, step, seconds, r in rows:
            print(f"{n:>5}^3 {mode:>8} {step:>5} {seconds:>10.4f} {seconds / max(base, 1e-9):>10.1f} "
                  f"{r.iterations:>6} {r.linear_iterations:>5} {r.residual:>9.1e} "
                  f"{r.substrate_imbalance:>9.1e} {r.mean_substrate:>9.2e}")
        sys.stdout.flush()


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [30, 64, 128])
