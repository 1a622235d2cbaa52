"""A full run of a named scenario (default: `unconfined`, 50 um cube, 15000 steps): wall time,
particles at the end, particle-steps per second and the share of time in mechanics, biology
(division, extraction, growth and the nutrient solve), and output.

    python benchmarks/bench_run.py [SCENARIO] [STEPS] [--family F --n-unit N --d-bar D]
"""

from __future__ import annotations

import argparse
import tempfile
import time

from porofilm.runs import prepare, with_overrides
from porofilm.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("scenario", nargs="?", default="unconfined")
    parser.add_argument("steps", nargs="?", type=int, default=None)
    parser.add_argument("--family")
    parser.add_argument("--n-unit", type=int)
    parser.add_argument("--d-bar", type=float)
    args = parser.parse_args()
    scenario = with_overrides(load_scenario(args.scenario), steps=args.steps, family=args.family,
                              n_unit=args.n_unit, d_bar=args.d_bar)
    with tempfile.TemporaryDirectory() as folder:
        warm = prepare(with_overrides(scenario, steps=200), None)  # compile the kernels first
        warm.run()
        simulation = prepare(scenario, folder)
        started = time.perf_counter()
        summary = simulation.run()
        wall = time.perf_counter() - started
    timings = simulation.timings
    print(f"scenario {scenario.name}: {summary.steps} steps, {wall:.1f} s wall")
    print(f"particles at the end: {summary.n_het + summary.n_eps} (HET {summary.n_het}, EPS {summary.n_eps}), "
          f"N_bio {summary.n_bio}")
    print(f"particle-steps: {summary.particle_steps:.3e}, {summary.particle_steps / wall / 1e6:.2f} M per wall second")
    accounted = sum(timings.values())
    for name, seconds in timings.items():
        print(f"  {name:<10} {seconds:8.1f} s  {100 * seconds / wall:5.1f} %")
    print(f"  {'other':<10} {wall - accounted:8.1f} s  {100 * (wall - accounted) / wall:5.1f} %")


if __name__ == "__main__":
    main()
