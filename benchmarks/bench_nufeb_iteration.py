"""NUFEB-mode nutrient iteration: ns per cell update per nutrient, current kernel against the
baseline (the first, cell-by-cell form) in the same process, on 1 and 2 threads.

A biofilm-like case: HET density in the lower third of an n^3 grid over the paper's 50 um box,
D x 0.8 where biomass is, 100 sweeps per call as in the seed study. Prints medians of 5 calls
and the largest relative difference between the two kernels' fields.

    python benchmarks/bench_nufeb_iteration.py [n ...]      (default 30 60)
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from nufeb_iteration_baseline import pseudo_time_iteration as baseline_iteration  # noqa: E402

from porofilm.nutrients.explicit_kernel import pseudo_time_iteration  # noqa: E402
from porofilm.params import MonodParams  # noqa: E402

SWEEPS = 100


def biofilm_case(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    shape = (n, n, n)
    het = np.zeros(shape)
    het[:, :, : n // 3] = 60.0 * rng.random((n, n, n // 3))
    conc = 1e-4 * (0.5 + 0.5 * rng.random((2,) + shape))
    padded = np.full((2, n + 2, n + 2, n + 2), 1e-4)
    factor = np.where(het > 0, 0.8, 1.0)
    diffusion = np.stack([1.6e-9 * factor, 2.3e-9 * factor])
    return conc, padded, het, diffusion


def timed(kernel, case, n: int, repeats: int = 5):
    monod = MonodParams()
    h = 50e-6 / n
    tau = min(1e-4, 0.99 * h * h / (6 * 2.3e-9))
    samples = []
    result = None
    for repeat in range(repeats + 1):
        conc, padded, het, diffusion = (a.copy() for a in case)
        started = time.perf_counter()
        kernel(conc, padded, het, diffusion, np.array([1e-4, 1e-4]), h, tau, 1e-30, 1e-20, SWEEPS,
               monod.mu_max_per_s, monod.ks_substrate_kg_m3, monod.ks_oxygen_kg_m3, monod.substrate_per_growth,
               monod.oxygen_per_growth, monod.maintenance_per_s)
        if repeat:  # the first call compiles
            samples.append(time.perf_counter() - started)
        result = conc
    return statistics.median(samples), result


def main(sizes) -> None:
    print(f"{'grid':>6} {'threads':>7} {'baseline ns':>12} {'current ns':>11} {'speed-up':>9} {'max rel diff':>13}")
    for n in sizes:
        case = biofilm_case(n)
        updates = SWEEPS * n**3 * 2
        for threads in (1, 2):
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            base, base_conc = timed(baseline_iteration, case, n)
            now, conc = timed(pseudo_time_iteration, case, n)
            diff = float(np.max(np.abs(conc - base_conc) / base_conc))
            print(f"{n:>5}^3 {threads:>7} {base / updates * 1e9:>12.2f} {now / updates * 1e9:>11.2f} "
                  f"{base / now:>8.1f}x {diff:>13.1e}")
            sys.stdout.flush()


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [30, 60])
