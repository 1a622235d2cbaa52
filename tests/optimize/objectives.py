"""Picklable objectives for the study tests (imported by worker processes too)."""

from __future__ import annotations

import time
from dataclasses import dataclass

from porofilm.evaluation import EvaluationResult
from porofilm.optimize.benchmark_problems import branin


@dataclass(frozen=True)
class SlowBranin:
    """Branin-MI with a pause, and info recorded on the trial (minimized)."""

    sleep_s: float = 0.0

    def __call__(self, params, seed):
        time.sleep(self.sleep_s)
        value = float(branin(params["n_unit"] - 6.0, params["d_bar"]))
        return EvaluationResult(value, {"run_dir": f"runs/{seed}", "n_het": int(seed % 1000)})


@dataclass(frozen=True)
class Troublesome:
    """Branin-MI that raises on the lowest third of d_bar, gives NaN or hangs on n_unit 15."""

    hang_s: float = 60.0

    def __call__(self, params, seed):
        if params["d_bar"] < 5.0:
            raise RuntimeError(f"mesh failed for d_bar = {params['d_bar']:.3f}")
        if params["n_unit"] == 14:
            return float("nan")
        if params["n_unit"] == 15:
            time.sleep(self.hang_s)
        return float(branin(params["n_unit"] - 6.0, params["d_bar"]))


@dataclass(frozen=True)
class NumbaThreads:
    """Returns the number of threads numba kernels get in the process that evaluates it."""

    def __call__(self, params, seed):
        import numba

        return float(numba.get_num_threads())


@dataclass(frozen=True)
class SlowBraninCurrin:
    """Branin-Currin (two quantities, both minimized) with a pause."""

    sleep_s: float = 0.0

    def __call__(self, params, seed):
        from porofilm.optimize.benchmark_problems import BenchmarkObjective

        time.sleep(self.sleep_s)
        return BenchmarkObjective("branin-currin")(params, seed)
