"""Benchmark porofilm's Bayesian optimization against peers on four test problems.

Problems (minimized): Branin, Hartmann6, Branin-MI (n_unit integer in 1..15, d_bar continuous,
x0 = n_unit - 6) and noisy Hartmann6 (sigma 0.15). Every method starts from the same scrambled
Sobol designs of each seed, then runs to ``--evals`` evaluations. Printed: the median over
seeds of log10 simple regret after 10, 20 and 40 evaluations (the noise-free value of the best
observed design minus the minimum) and the mean seconds per suggestion. Peers, when installed
(the ``bench`` extra): bayes_opt (its defaults, EI with xi = 1e-4: the seed study's tool) and
Optuna's GPSampler. Finally the time of one suggestion with ``--large`` observations.

    python benchmarks/bench_bo.py --seeds 20 --evals 40 --record runs.jsonl
    python benchmarks/bench_bo.py --record runs.jsonl --table-only   # the table so far
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import bench_bo_suite as suite  # noqa: E402
from bo_problems import OwnProblem  # noqa: E402

from porofilm.optimize.sampler import SamplerSettings, make_sampler  # noqa: E402
from porofilm.optimize.benchmark_problems import BENCHMARK_OBJECTIVES, BenchmarkObjective, objective_minimum, objective_space  # noqa: E402
from porofilm.torch_threads import torch_threads  # noqa: E402

PORO_METHODS = ("logei", "ei", "ucb", "paper-ei")


def run_porofilm(name, acquisition, seed, n_init, evals):
    return suite.run_porofilm(OwnProblem(name), seed, n_init, evals, {"acquisition": acquisition})


def run_random(name, seed, n_init, evals):
    return suite.run_random(OwnProblem(name), seed, n_init, evals)


def run_bayes_opt(name, seed, n_init, evals):
    return suite.run_bayes_opt(OwnProblem(name), seed, n_init, evals)


def run_optuna_gp(name, seed, n_init, evals):
    return suite.run_optuna_gp(OwnProblem(name), seed, n_init, evals)


def log_regret(name, designs, values, upto):
    f = BenchmarkObjective(name)
    best = int(np.argmin(values[:upto]))
    return math.log10(max(f.noise_free(designs[best]) - objective_minimum(name), 1e-12))


def _summary(records, problems, methods, checkpoints):
    """Print the table of medians from records {(problem, method, seed): {"regret": {...}, "times": [...]}}."""
    seeds = sorted({seed for (_, _, seed) in records})
    print(f"median log10 simple regret over the seeds run (up to {len(seeds)}), then BO; s/suggestion")
    for name in problems:
        print(f"\n{name}")
        print(f"  {'method':<10}" + "".join(f"{'@' + str(c):>9}" for c in checkpoints) + f"{'s/sugg':>9}{'seeds':>7}")
        for method in methods:
            rows = [r for (p, m, _), r in records.items() if p == name and m == method]
            if not rows:
                continue
            times = [t for r in rows for t in r["times"]]
            cells = "".join(f"{np.median([r['regret'][str(c)] for r in rows]):9.2f}" for c in checkpoints)
            print(f"  {method:<10}{cells}{np.mean(times) if times else 0.0:9.3f}{len(rows):7d}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--evals", type=int, default=40)
    parser.add_argument("--n-init", type=int, default=10)
    parser.add_argument("--problems", nargs="+", default=list(BENCHMARK_OBJECTIVES), choices=BENCHMARK_OBJECTIVES)
    parser.add_argument("--methods", nargs="+", default=None)
    parser.add_argument("--large", type=int, default=500, help="observations for the timing of one suggestion (0: skip)")
    parser.add_argument("--record", default=None, help="JSON-lines file: every finished run is appended, runs found there are skipped")
    parser.add_argument("--table-only", action="store_true", help="print the table of the --record file and stop")
    args = parser.parse_args()
    warnings.simplefilter("ignore")

    methods = {m: (lambda n, s, i, e, m=m: run_porofilm(n, m, s, i, e)) for m in PORO_METHODS}
    methods["random"] = run_random
    try:
        import bayes_opt  # noqa: F401

        methods["bayes_opt"] = run_bayes_opt
    except ImportError:
        print("bayes_opt not installed: skipped (pip install '.[bench]')")
    methods["optuna-gp"] = run_optuna_gp
    if args.methods:
        methods = {k: v for k, v in methods.items() if k in args.methods}

    checkpoints = [c for c in (10, 20, 40) if c <= args.evals]
    records = {}
    if args.record and os.path.exists(args.record):
        with open(args.record) as handle:
            for line in handle:
                r = json.loads(line)
                if r["evals"] == args.evals and r["n_init"] == args.n_init:
                    records[(r["problem"], r["method"], r["seed"])] = r
    if args.table_only:
        _summary(records, args.problems, methods, checkpoints)
        return

    # Seeds outermost: an interrupted run still covers every method and problem evenly.
    with torch_threads(1):
        for seed in range(args.seeds):
            for name in args.problems:
                for method, run in methods.items():
                    if (name, method, seed) in records:
                        continue
                    designs, values, times = run(name, seed, args.n_init, args.evals)
                    r = {
                        "problem": name, "method": method, "seed": seed, "evals": args.evals, "n_init": args.n_init,
                        "regret": {str(c): log_regret(name, designs, values, c) for c in checkpoints}, "times": times,
                    }
                    records[(name, method, seed)] = r
                    if args.record:
                        with open(args.record, "a") as handle:
                            handle.write(json.dumps(r) + "\n")
        _summary(records, args.problems, methods, checkpoints)
        if args.large:
            _large(args.large)


def _large(n_observations: int) -> None:
    print(f"\nseconds for one suggestion with {n_observations} observations (median of 3)")
    for name in ("branin-mi", "hartmann6-noisy"):
        f, space = BenchmarkObjective(name), objective_space(name)
        rng = np.random.default_rng(0)
        designs = [space.from_uniform(u) for u in rng.random((n_observations, space.dim))]
        values = np.array([-f(d, k) for k, d in enumerate(designs)])
        for acquisition in ("logei", "paper-ei"):
            sampler = make_sampler(space, SamplerSettings(acquisition=acquisition, noisy=f.noisy), 0)
            units = np.array([sampler.unit_of(d) for d in designs])
            elapsed = []
            for k in range(3):
                start = time.perf_counter()
                sampler.propose(n_observations + k, units, values)
                elapsed.append(time.perf_counter() - start)
            print(f"  {name:<16}{acquisition:<10}{np.median(elapsed):8.2f} s", flush=True)


if __name__ == "__main__":
    main()
