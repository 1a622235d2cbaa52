"""porofilm's Bayesian optimization against its peers on the suite of benchmarks/bo_problems.py.

Methods: porofilm's default (``SamplerSettings`` with only ``noisy`` and ``n_init`` set: logei
and the deterministic model on deterministic problems, lognei and the noisy model on noisy
ones), random search, bayes_opt (its defaults, EI with xi = 1e-4), Optuna's GPSampler
(``deterministic_objective`` set on deterministic problems) and BoTorch's defaults
(``botorch``: SingleTaskGP with its default priors, fitted by ``fit_gpytorch_mll``,
qLogExpectedImprovement of the best observed value, ``optimize_acqf`` with 10 restarts from
512 raw points, integer inputs rounded). Every method starts from the same scrambled Sobol
designs of each seed, then runs to ``--evals`` evaluations. ``--variant NAME=JSON`` adds a
porofilm method with changed settings, e.g. the symmetric length-scale prior with a = 0.1,
``--variant 'a01={"dimension_scaled_prior": false, "lengthscale_penalty": 0.1}'`` (keys:
SamplerSettings fields, or module constants of the GP and the warping listed in ``VARIANT_KEYS``).

Each finished run is appended to the ``--record`` JSON-lines file (problem, method, seed,
evals, n_init, the noise-free value of every evaluated design, whether each was observed as
the best so far, seconds per suggestion, the versions of the packages involved); runs found
there are skipped, so an interrupted benchmark resumes. Seeds run outermost. ``--table-only``
prints the table of the record: per problem, the median over seeds of log10 simple regret
after 10, 20 and 40 evaluations with its interquartile range, the rank of porofilm's default
among the peers at each count, and the mean seconds per suggestion.

    python benchmarks/bench_bo_suite.py --half reporting --seeds 10 --record docs/results/bo-suite/runs.jsonl
    python benchmarks/bench_bo_suite.py --record docs/results/bo-suite/runs.jsonl --table-only
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from bo_problems import HALVES, PROBLEMS, half_of  # noqa: E402

from porofilm.optimize import gp as gp_module  # noqa: E402
from porofilm.optimize import warping as warping_module  # noqa: E402
from porofilm.optimize.sampler import BayesianSampler, SamplerSettings, make_sampler  # noqa: E402
from porofilm.optimize.space import IntParam  # noqa: E402
from porofilm.optimize.study import evaluation_seed  # noqa: E402
from porofilm.torch_threads import torch_threads  # noqa: E402

DEFAULT = "porofilm"
PEERS = ("optuna-gp", "bayes_opt", "botorch", "random")
CHECKPOINTS = (10, 20, 40)
VARIANT_KEYS = {"lengthscale_penalty": (gp_module, "_LENGTHSCALE_PENALTY"),
                "noise_prior": (gp_module, "_NOISE_PRIOR"),
                "outputscale_prior": (gp_module, "_OUTPUTSCALE_PRIOR"),
                "lengthscale_floor": (gp_module, "_LENGTHSCALE_FLOOR"),
                "dimension_scaled_prior": (gp_module, "_DIMENSION_SCALED_PRIOR"),
                "power_exponent_bounds": (warping_module, "_EXPONENT_BOUNDS")}
"""Variant keys that set a module constant of porofilm.optimize.gp or .warping for the run."""


def sobol_designs(problem, seed: int, n_init: int) -> list[dict]:
    """The common start: the first ``n_init`` points of the seed's scrambled Sobol sequence."""
    sampler = BayesianSampler(problem.space, SamplerSettings(n_init=n_init), seed)
    return [sampler.sobol_point(k).design for k in range(n_init)]


@contextlib.contextmanager
def _module_constants(changes: dict):
    """Set ``{(module, name): value}`` for the block (lists as tuples), then restore them."""
    saved = {key: getattr(*key) for key in changes}
    try:
        for (module, name), value in changes.items():
            setattr(module, name, tuple(value) if isinstance(value, list) else value)
        yield
    finally:
        for (module, name), value in saved.items():
            setattr(module, name, value)


def run_porofilm(problem, seed, n_init, evals, variant=None, feasible=None):
    """porofilm's sampler, proposing from its own history; ``variant``: settings to change."""
    variant = dict(variant or {})
    constants = {VARIANT_KEYS[k]: variant.pop(k) for k in list(variant) if k in VARIANT_KEYS}
    settings = SamplerSettings(**{"n_init": n_init, "noisy": problem.noisy, **variant})
    sampler = make_sampler(problem.space, settings, seed, feasible=feasible)
    space = problem.space
    units, values, designs, times = [], [], [], []
    with _module_constants(constants):
        for k in range(evals):
            start = time.perf_counter()
            proposal = sampler.propose(k, np.array(units).reshape(-1, space.dim), np.array(values))
            if proposal.phase == "bo":
                times.append(time.perf_counter() - start)
            designs.append(proposal.design)
            units.append(proposal.unit)
            values.append(-problem(proposal.design, evaluation_seed(seed, k)))
    return designs, [-v for v in values], times


def run_random(problem, seed, n_init, evals):
    rng = np.random.default_rng(seed)
    space = problem.space
    designs = sobol_designs(problem, seed, n_init) + [space.from_uniform(rng.random(space.dim)) for _ in range(evals - n_init)]
    return designs, [problem(d, evaluation_seed(seed, k)) for k, d in enumerate(designs)], []


def run_bayes_opt(problem, seed, n_init, evals):
    from bayes_opt import BayesianOptimization, acquisition

    space = problem.space
    bounds = {p.name: (p.low, p.high + 1 - 1e-9) if isinstance(p, IntParam) else (p.low, p.high) for p in space.params}

    def floor(params):
        return {p.name: int(math.floor(params[p.name])) if isinstance(p, IntParam) else float(params[p.name]) for p in space.params}

    optimizer = BayesianOptimization(
        f=None, pbounds=bounds, acquisition_function=acquisition.ExpectedImprovement(xi=1e-4, random_state=seed),
        random_state=seed, verbose=0, allow_duplicate_points=True,
    )
    designs, values, times = [], [], []
    for k, design in enumerate(sobol_designs(problem, seed, n_init)):
        relaxed = {p.name: design[p.name] + 0.5 if isinstance(p, IntParam) else design[p.name] for p in space.params}
        value = problem(design, evaluation_seed(seed, k))
        optimizer.register(params=relaxed, target=-value)
        designs.append(design), values.append(value)
    for k in range(n_init, evals):
        start = time.perf_counter()
        relaxed = optimizer.suggest()
        times.append(time.perf_counter() - start)
        design = floor(relaxed)
        value = problem(design, evaluation_seed(seed, k))
        optimizer.register(params=relaxed, target=-value)
        designs.append(design), values.append(value)
    return designs, values, times


def run_optuna_gp(problem, seed, n_init, evals):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = problem.space
    study = optuna.create_study(sampler=optuna.samplers.GPSampler(
        seed=seed, n_startup_trials=n_init, deterministic_objective=not problem.noisy))
    for design in sobol_designs(problem, seed, n_init):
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
        return problem(design, evaluation_seed(seed, trial.number))

    study.optimize(objective, n_trials=evals)
    return [t.params for t in study.trials], [t.value for t in study.trials], times


def run_botorch(problem, seed, n_init, evals):
    """BoTorch's defaults on the unit cube; the proposal's integer inputs are rounded."""
    import torch
    from botorch.acquisition import qLogExpectedImprovement
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from botorch.optim import optimize_acqf
    from gpytorch.mlls import ExactMarginalLogLikelihood

    space = problem.space
    designs = sobol_designs(problem, seed, n_init)
    values = [problem(d, evaluation_seed(seed, k)) for k, d in enumerate(designs)]
    bounds = torch.stack([torch.zeros(space.dim), torch.ones(space.dim)]).double()
    times = []
    for k in range(n_init, evals):
        start = time.perf_counter()
        torch.manual_seed(seed * 100_003 + k)
        x = torch.tensor(np.array([space.to_unit(d) for d in designs]), dtype=torch.float64)
        y = -torch.tensor(values, dtype=torch.float64).reshape(-1, 1)
        model = SingleTaskGP(x, y)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit_gpytorch_mll(ExactMarginalLogLikelihood(model.likelihood, model))
            candidate, _ = optimize_acqf(qLogExpectedImprovement(model, best_f=y.max()), bounds=bounds, q=1,
                                         num_restarts=10, raw_samples=512)
        times.append(time.perf_counter() - start)
        design = space.from_unit(candidate[0].numpy())
        designs.append(design)
        values.append(problem(design, evaluation_seed(seed, k)))
    return designs, values, times


RUNNERS = {"random": run_random, "bayes_opt": run_bayes_opt, "optuna-gp": run_optuna_gp, "botorch": run_botorch}
PEER_PACKAGES = {"bayes_opt": "bayes_opt"}
"""Peers whose package comes with the ``bench`` extra only (``make bench`` installs it)."""


def require_peer_packages(methods) -> None:
    """Exit with status 2 and one line naming what to install when a method's package is
    missing, before any run starts (rather than a traceback when its first run does)."""
    missing = [m for m in methods if m in PEER_PACKAGES and importlib.util.find_spec(PEER_PACKAGES[m]) is None]
    if missing:
        print(f"error: --methods {' '.join(missing)} needs the 'bench' extra: run `make bench` or "
              f"`pip install -e '.[bench]'`, or leave {', '.join(missing)} out of --methods", file=sys.stderr)
        sys.exit(2)


RECORDED_PACKAGES = ("porofilm", "torch", "botorch", "gpytorch", "optuna", "bayesian-optimization", "greenlet")
"""Packages whose versions each record carries (None: not installed; Optuna's GPSampler runs its
restarts in lockstep only with greenlet)."""


def package_versions() -> dict[str, str | None]:
    """{package: installed version or None} of :data:`RECORDED_PACKAGES`."""
    from importlib import metadata

    versions = {}
    for name in RECORDED_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def record_of(problem, method, seed, n_init, evals, designs, values, times) -> dict:
    """The JSON record of one run: noise-free value of every design, which were best so far, the
    seconds per suggestion and the versions of the packages that ran it."""
    best, incumbent = [], math.inf
    for value in values:
        best.append(bool(value < incumbent))
        incumbent = min(incumbent, value)
    return {"problem": problem.name, "method": method, "seed": seed, "evals": evals, "n_init": n_init,
            "true": [problem.noise_free(d) for d in designs], "best_so_far": best, "times": times,
            "versions": package_versions()}


def chosen_value(record: dict, upto: int) -> float:
    """The noise-free value of the best observed design within the first ``upto`` evaluations."""
    return [t for t, b in zip(record["true"][:upto], record["best_so_far"][:upto], strict=True) if b][-1]


def log_regret(record: dict, minimum: float, upto: int) -> float:
    """log10 of :func:`chosen_value` minus the minimum (at least 1e-12)."""
    return math.log10(max(chosen_value(record, upto) - minimum, 1e-12))


def read_records(path: str | None, evals: int, n_init: int) -> dict:
    records = {}
    if path and os.path.exists(path):
        with open(path) as handle:
            for line in handle:
                r = json.loads(line)
                if r["evals"] == evals and r["n_init"] == n_init:
                    records[(r["problem"], r["method"], r["seed"])] = r
    return records


def runs_by_method(records: dict, problem: str) -> dict[str, list[dict]]:
    """{method: its runs of ``problem``}, on the seeds that porofilm's default and every peer
    present have run, so that their medians share their seeds (a variant's runs count on
    those seeds too, so its median may rest on fewer)."""
    runs = {(m, seed): r for (p, m, seed), r in records.items() if p == problem}
    compared = {m for m, _ in runs} & {DEFAULT, *PEERS} or {m for m, _ in runs}
    complete = {seed for _, seed in runs if all((m, seed) in runs for m in compared)}
    methods: dict[str, list[dict]] = {}
    for (m, seed), r in sorted(runs.items()):
        if seed in complete:
            methods.setdefault(m, []).append(r)
    return methods


def summary(records: dict, problems) -> dict:
    """{problem: {"half", "methods": {method: {"median": {c: ..}, "q25", "q75", "seeds",
    "s_per_suggestion"}}, "rank": {c: porofilm's rank among the peers, 1 = lowest median
    regret, ties shared}, "gap": {c: porofilm's median minus the best peer's (decades)}}}."""
    out = {}
    for name in problems:
        checkpoints = CHECKPOINTS
        minimum = PROBLEMS[name].minimum
        methods = runs_by_method(records, name)
        table = {}
        for method, rows in methods.items():
            checkpoints = [c for c in checkpoints if c <= min(r["evals"] for r in rows)]
            regrets = {c: [log_regret(r, minimum, c) for r in rows] for c in checkpoints}
            times = [t for r in rows for t in r["times"]]
            table[method] = {"median": {c: float(np.median(v)) for c, v in regrets.items()},
                             "q25": {c: float(np.percentile(v, 25)) for c, v in regrets.items()},
                             "q75": {c: float(np.percentile(v, 75)) for c, v in regrets.items()},
                             "seeds": len(rows), "s_per_suggestion": float(np.mean(times)) if times else 0.0}
        rank, gap = {}, {}
        peers = [m for m in PEERS if m in table]
        if DEFAULT in table and peers:
            for c in checkpoints:
                mine = table[DEFAULT]["median"][c]
                rank[c] = 1 + sum(table[m]["median"][c] < mine - 1e-9 for m in peers)
                gap[c] = mine - min(table[m]["median"][c] for m in peers)
        out[name] = {"half": half_of(name), "methods": table, "rank": rank, "gap": gap}
    return out


def print_table(records: dict, problems, methods) -> None:
    result = summary(records, problems)
    print("median log10 simple regret [IQR] over seeds; porofilm's rank among the peers; s per suggestion")
    for name in problems:
        table, rank = result[name]["methods"], result[name]["rank"]
        print(f"\n{name}  rank " + " ".join(f"@{c}: {rank.get(c, '-')}" for c in CHECKPOINTS))
        for method in methods:
            if method not in table:
                continue
            row = table[method]
            cells = "".join(f"  {row['median'][c]:6.2f} [{row['q25'][c]:6.2f},{row['q75'][c]:6.2f}]"
                            if c in row["median"] else f"  {'-':>22}" for c in CHECKPOINTS)
            print(f"  {method:<14}{cells}  {row['s_per_suggestion']:6.3f} s  {row['seeds']:3d} seeds", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--half", choices=sorted(HALVES), nargs="+", default=["reporting"])
    parser.add_argument("--problems", nargs="+", default=None, choices=sorted(PROBLEMS))
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--evals", type=int, default=40)
    parser.add_argument("--n-init", type=int, default=10)
    parser.add_argument("--methods", nargs="*", default=[DEFAULT, *PEERS], help="none: only the --variant methods")
    parser.add_argument("--variant", action="append", default=[], help="NAME=JSON: a porofilm method with changed settings")
    parser.add_argument("--record", default=None)
    parser.add_argument("--table-only", action="store_true")
    parser.add_argument("--summary", default=None, help="JSON file for the summary of the record (docs/results/render.py reads it)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    problems = args.problems or [p.name for half in args.half for p in HALVES[half]]
    runners = {}
    for method in args.methods:
        runners[method] = (lambda p, s, i, e: run_porofilm(p, s, i, e)) if method == DEFAULT else RUNNERS[method]
    for spec in args.variant:
        name, _, settings = spec.partition("=")
        runners[name] = lambda p, s, i, e, v=json.loads(settings): run_porofilm(p, s, i, e, v)
    records = read_records(args.record, args.evals, args.n_init)
    if not args.table_only:
        require_peer_packages(runners)
    if args.table_only:
        present = [p for p in problems if any(key[0] == p for key in records)]
        print_table(records, present, [*runners, *sorted({m for (_, m, _) in records} - set(runners))])
        if args.summary:
            Path(args.summary).write_text(json.dumps(summary(records, present), indent=1) + "\n")
        return
    with torch_threads(1):
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for name in problems:
                problem = PROBLEMS[name]
                for method, run in runners.items():
                    if (name, method, seed) in records:
                        continue
                    designs, values, times = run(problem, seed, args.n_init, args.evals)
                    r = record_of(problem, method, seed, args.n_init, args.evals, designs, values, times)
                    records[(name, method, seed)] = r
                    if args.record:
                        Path(args.record).parent.mkdir(parents=True, exist_ok=True)
                        with open(args.record, "a") as handle:
                            handle.write(json.dumps(r) + "\n")
    print_table(records, problems, list(runners))


if __name__ == "__main__":
    main()
