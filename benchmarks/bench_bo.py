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
import time
import warnings

import numpy as np

from porofilm.optimize.sampler import BayesianSampler, SamplerSettings, make_sampler
from porofilm.optimize.space import IntParam
from porofilm.optimize.study import evaluation_seed
from porofilm.optimize.benchmark_problems import BENCHMARK_OBJECTIVES, BenchmarkObjective, objective_minimum, objective_space
from porofilm.torch_threads import torch_threads

PORO_METHODS = ("logei", "ei", "ucb", "paper-ei")


def _sobol_designs(name: str, seed: int, n_init: int) -> list[dict]:
    sampler = BayesianSampler(objective_space(name), SamplerSettings(n_init=n_init), seed)
    return [sampler.sobol_point(k).design for k in range(n_init)]


def run_porofilm(name, acquisition, seed, n_init, evals):
    f, space = BenchmarkObjective(name), objective_space(name)
    sampler = make_sampler(space, SamplerSettings(acquisition=acquisition, n_init=n_init, noisy=f.noisy), seed)
    units, values, designs, times = [], [], [], []
    for k in range(evals):
        start = time.perf_counter()
        proposal = sampler.propose(k, np.array(units).reshape(-1, space.dim), np.array(values))
        if proposal.phase == "bo":
            times.append(time.perf_counter() - start)
        designs.append(proposal.design)
        units.append(proposal.unit)
        values.append(-f(proposal.design, evaluation_seed(seed, k)))
    return designs, [-v for v in values], times


def run_random(name, seed, n_init, evals):
    f, space = BenchmarkObjective(name), objective_space(name)
    rng = np.random.default_rng(seed)
    designs = _sobol_designs(name, seed, n_init) + [space.from_uniform(rng.random(space.dim)) for _ in range(evals - n_init)]
    return designs, [f(d, evaluation_seed(seed, k)) for k, d in enumerate(designs)], []


def run_bayes_opt(name, seed, n_init, evals):
    from bayes_opt import BayesianOptimization, acquisition

    f, space = BenchmarkObjective(name), objective_space(name)
    bounds = {p.name: (p.low, p.high + 1 - 1e-9) if isinstance(p, IntParam) else (p.low, p.high) for p in space.params}

    def floor(params):
        return {p.name: int(math.floor(params[p.name])) if isinstance(p, IntParam) else float(params[p.name]) for p in space.params}

    optimizer = BayesianOptimization(
        f=None, pbounds=bounds, acquisition_function=acquisition.ExpectedImprovement(xi=1e-4, random_state=seed),
        random_state=seed, verbose=0, allow_duplicate_points=True,
    )
    designs, values, times = [], [], []
    for k, design in enumerate(_sobol_designs(name, seed, n_init)):
        relaxed = {p.name: design[p.name] + 0.5 if isinstance(p, IntParam) else design[p.name] for p in space.params}
        value = f(design, evaluation_seed(seed, k))
        optimizer.register(params=relaxed, target=-value)
        designs.append(design), values.append(value)
    for k in range(n_init, evals):
        start = time.perf_counter()
        relaxed = optimizer.suggest()
        times.append(time.perf_counter() - start)
        design = floor(relaxed)
        value = f(design, evaluation_seed(seed, k))
        optimizer.register(params=relaxed, target=-value)
        designs.append(design), values.append(value)
    return designs, values, times


def run_optuna_gp(name, seed, n_init, evals):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    f, space = BenchmarkObjective(name), objective_space(name)
    study = optuna.create_study(sampler=optuna.samplers.GPSampler(seed=seed, n_startup_trials=n_init, deterministic_objective=not f.noisy))
    for design in _sobol_designs(name, seed, n_init):
        study.enqueue_trial(design)
    times = []

    def objective(trial):
        start = time.perf_counter()
        design = {
            p.name: trial.suggest_int(p.name, p.low, p.high) if isinstance(p, IntParam) else trial.suggest_float(p.name, p.low, p.high)
            for p in space.params
        }
        if trial.number >= n_init:
            times.append(time.perf_counter() - start)
        return f(design, evaluation_seed(seed, trial.number))

    study.optimize(objective, n_trials=evals)
    return [t.params for t in study.trials], [t.value for t in study.trials], times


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
