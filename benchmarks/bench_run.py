"""Whole paper-box runs, the unit of cost of a design study: CPU seconds per run against NUFEB
v1's, the split by phase, the nutrient iteration's ns per cell update and the mechanics'
particle-steps per CPU second, each the median of ``--repeats`` runs (default 3).

Default cases: ``unconfined`` and the membrane N 10, D 0.5 on the paper's box (NUFEB mode,
1000 HET, 15000 steps). NUFEB v1 ran the unconfined case in 25.7 CPU-s on this machine kind
(SPEC section 9 and docs/performance.md), the reference for every ratio printed.

    python benchmarks/bench_run.py [--steps N] [--threads T] [--repeats R] [--case NAME ...]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import numpy as np

from porofilm.run_directory import prepare, with_overrides
from porofilm.scenario import load_scenario

NUFEB_UNCONFINED_CPU_S = 25.7

CASES = {
    "unconfined": ("unconfined", {}),
    "membrane-n10-d0.5": ("membrane", {"family": "membrane", "n_unit": 10, "d_bar": 0.5}),
    "lattice-n2-d0.4": ("lattice", {"family": "lattice", "n_unit": 2, "d_bar": 0.4}),
    "spheres-n3-d0.9": ("spheres", {"family": "spheres", "n_unit": 3, "d_bar": 0.9}),
}


def measure(scenario, threads: int) -> dict:
    """One run in a temporary folder: CPU and wall seconds, the phase timings, ns per cell
    update per nutrient and particle-steps per mechanics second."""
    with tempfile.TemporaryDirectory() as folder:
        simulation = prepare(scenario, folder, threads=threads)
        cpu = time.process_time()
        wall = time.perf_counter()
        summary = simulation.run()
        wall = time.perf_counter() - wall
        cpu = time.process_time() - cpu
        sweeps = np.loadtxt(f"{folder}/timeseries.csv", delimiter=",", skiprows=1,
                            usecols=_column(f"{folder}/timeseries.csv", "nutrient_iterations"))
    timings = simulation.timings
    cells = int(np.prod(scenario.grid.shape))
    updates = 2 * cells * float(np.sum(sweeps))
    return {
        "cpu_s": cpu, "wall_s": wall, **{f"{k}_s": v for k, v in timings.items()},
        "ns_per_update": 1e9 * timings["nutrients"] / updates if updates else float("nan"),
        "mechanics_m_per_s": summary.particle_steps / timings["mechanics"] / 1e6,
        "particles": summary.n_het + summary.n_eps, "n_bio": summary.n_bio,
    }


def _column(path: str, name: str) -> int:
    with open(path) as handle:
        return handle.readline().strip().split(",").index(name)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", action="append", choices=sorted(CASES), help="default: unconfined and membrane")
    parser.add_argument("--steps", type=int, default=None, help="default: the scenario's (15000)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    cases = args.case or ["unconfined", "membrane-n10-d0.5"]
    warm = prepare(with_overrides(load_scenario("membrane"), steps=200, family="membrane", n_unit=10, d_bar=0.5),
                   None, threads=args.threads)
    warm.run()  # compile the kernels first
    print(f"{'case':<20} {'CPU-s':>7} {'wall s':>7} {'vs NUFEB':>8} {'mech s':>7} {'nutr s':>7} {'bio s':>6} "
          f"{'ns/upd':>7} {'M p-st/s':>8} {'particles':>9}")
    for case in cases:
        name, overrides = CASES[case]
        scenario = with_overrides(load_scenario(name), steps=args.steps, **overrides)
        runs = [measure(scenario, args.threads) for _ in range(args.repeats)]
        med = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
        print(f"{case:<20} {med['cpu_s']:>7.1f} {med['wall_s']:>7.1f} {NUFEB_UNCONFINED_CPU_S / med['cpu_s']:>7.2f}x "
              f"{med['mechanics_s']:>7.1f} {med['nutrients_s']:>7.1f} {med['biology_s']:>6.1f} "
              f"{med['ns_per_update']:>7.2f} {med['mechanics_m_per_s']:>8.2f} {med['particles']:>9.0f}", flush=True)


if __name__ == "__main__":
    main()
