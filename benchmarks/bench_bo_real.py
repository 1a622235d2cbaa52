"""Bayesian optimization on the simulator itself, without running it: the quick-scale table.

docs/results/bo-real-objective/table.csv holds N_bio of every membrane design of the quick
scenario on the grid N_unit 1..15 x D in {0.1, 0.2, ..., 0.9}, for seeds 1..3 (measure.py
there). Here that grid is a design space of two integers (n_unit, d_step with
D = 0.1 + 0.1 d_step); a trial of seed s, number k looks up the value of one of the
design's measured seeds (chosen by the evaluation seed), so that a method sees the
simulator's seed noise; regret is measured on the design's seed mean. Only the seeds that
every design has are used (a table still being measured may hold more for some). Minimized:
-N_bio.

Printed per method, over the benchmark's seeds: the evaluations needed to first evaluate a
design whose seed mean is within one seed standard deviation of the best design's (the
standard deviation of the best design's own seeds; with one seed measured, the best design
itself), the median regret in particles after 10, 20 and 40 evaluations (seed mean of the
best observed design below the best design's), and how many of the
40 evaluations went to designs whose scaffold blocks every cell (``blocks_cell``: 0 without
a run). ``porofilm-feasible`` is porofilm told which designs are blocked
(``feasible=``): it never proposes them, its Sobol start included. ``--variant NAME=JSON``
adds a porofilm method with changed settings (as in bench_bo_suite.py), told which designs
are blocked when the JSON has ``"feasible": true``.

    python benchmarks/bench_bo_real.py --seeds 10 --record docs/results/bo-real-objective/runs.jsonl
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
import warnings
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from bench_bo_suite import (  # noqa: E402
    PEERS, RUNNERS, chosen_value, read_records, record_of, require_peer_packages, run_porofilm, runs_by_method,
)

from porofilm.optimize.space import DesignSpace, IntParam  # noqa: E402
from porofilm.torch_threads import torch_threads  # noqa: E402

TABLE = Path(__file__).parents[1] / "docs" / "results" / "bo-real-objective" / "table.csv"
D_STEPS = 9
METHODS = ("porofilm", "porofilm-feasible", *PEERS)
CHECKPOINTS = (10, 20, 40)


@dataclass(frozen=True)
class TableProblem:
    """The measured membrane designs as a minimized problem (-N_bio)."""

    name: str = "membrane-quick-table"
    path: Path = TABLE
    runs: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        runs = defaultdict(dict)
        blocked = {}
        with open(self.path) if self.path.is_file() else open(os.devnull) as handle:
            for row in csv.DictReader(handle):
                key = (int(row["n_unit"]), int(round((float(row["d_bar"]) - 0.1) / 0.1)))
                runs[key][int(row["seed"])] = float(row["n_bio"])
                blocked[key] = row["blocked"] == "1"
        # Only the seeds measured for every design, so that every design's mean has the same seeds.
        shared = set.intersection(*(set(v) for v in runs.values())) if len(runs) == len(self.designs) else set()
        runs = {key: {s: v for s, v in values.items() if s in shared} for key, values in runs.items()}
        self.runs.update({"values": runs if shared else {}, "blocked": blocked})

    @property
    def space(self) -> DesignSpace:
        return DesignSpace((IntParam("n_unit", 1, 15), IntParam("d_step", 0, D_STEPS - 1)))

    @property
    def designs(self) -> list[tuple[int, int]]:
        return [(n, k) for n in range(1, 16) for k in range(D_STEPS)]

    def missing(self) -> list[tuple[int, int]]:
        return [key for key in self.designs if key not in self.runs["values"]]

    @property
    def noisy(self) -> bool:
        return True

    def _key(self, design) -> tuple[int, int]:
        return int(design["n_unit"]), int(design["d_step"])

    def seed_mean(self, key) -> float:
        return float(np.mean(list(self.runs["values"][key].values())))

    def noise_free(self, design) -> float:
        return -self.seed_mean(self._key(design))

    def __call__(self, design, seed: int) -> float:
        values = self.runs["values"][self._key(design)]
        seeds = sorted(values)
        return -values[seeds[int(seed) % len(seeds)]]

    def feasible(self, design) -> bool:
        return not self.runs["blocked"][self._key(design)]

    @property
    def minimum(self) -> float:
        return -max(self.seed_mean(key) for key in self.designs)

    @property
    def tolerance(self) -> float:
        """One standard deviation of the best design's seed values (0 with one seed)."""
        best = max(self.designs, key=self.seed_mean)
        values = list(self.runs["values"][best].values())
        return float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def evaluations_to_best(record: dict, problem: TableProblem) -> int | None:
    """The 1-based evaluation that first reaches a design within the tolerance (None: never)."""
    for k, value in enumerate(record["true"]):
        if value <= problem.minimum + problem.tolerance + 1e-9:
            return k + 1
    return None


def summary(records: dict, problem: TableProblem) -> dict:
    """Per method: median (and quartiles) of the evaluations to the best design (a run that
    never reaches it counts as evals + 1), the share that reached it, the median regret in
    particles at each checkpoint, the mean blocked evaluations and seconds per suggestion."""
    out = {}
    for method, rows in runs_by_method(records, problem.name).items():
        reach = [evaluations_to_best(r, problem) for r in rows]
        counted = [r if r is not None else rows[0]["evals"] + 1 for r in reach]
        times = [t for r in rows for t in r["times"]]
        out[method] = {
            "evals_to_best_median": float(np.median(counted)),
            "evals_to_best_q25": float(np.percentile(counted, 25)),
            "evals_to_best_q75": float(np.percentile(counted, 75)),
            "reached": sum(r is not None for r in reach), "seeds": len(rows),
            "regret": {c: float(np.median([chosen_value(r, c) - problem.minimum for r in rows]))
                       for c in CHECKPOINTS if c <= rows[0]["evals"]},
            "blocked_evaluations": float(np.mean([sum(r["blocked"]) for r in rows])),
            "s_per_suggestion": float(np.mean(times)) if times else 0.0,
        }
    return out


def print_table(records: dict, problem: TableProblem) -> None:
    result = summary(records, problem)
    seeds = {len(v) for v in problem.runs["values"].values()}
    print(f"{problem.name}: best seed mean {-problem.minimum:.1f}, tolerance {problem.tolerance:.1f} "
          f"(seeds per design {sorted(seeds)}), {sum(problem.runs['blocked'].values())} of 135 designs blocked")
    print(f"  {'method':<18}{'evals to best [IQR]':>22}{'reached':>9}" + "".join(f"{'regret@' + str(c):>11}" for c in CHECKPOINTS)
          + f"{'blocked evals':>15}{'s/sugg':>8}")
    for method in [m for m in METHODS if m in result] + sorted(set(result) - set(METHODS)):
        row = result[method]
        print(f"  {method:<18}{row['evals_to_best_median']:>9.1f} [{row['evals_to_best_q25']:4.1f}, {row['evals_to_best_q75']:4.1f}]"
              f"{row['reached']:>5d}/{row['seeds']:<3d}" + "".join(f"{row['regret'].get(c, math.nan):11.1f}" for c in CHECKPOINTS)
              + f"{row['blocked_evaluations']:15.1f}{row['s_per_suggestion']:8.3f}", flush=True)


def time_large(n_observations: int, repeats: int = 3) -> dict:
    """Median wall and CPU seconds of one porofilm proposal on the membrane's family space
    (N_unit 1..15, continuous D) with ``n_observations`` random observations, without and
    with the quick scenario's blocked-design check (``FamilyObjective.feasible``):
    {label: (wall_s, cpu_s)}."""
    import tempfile

    from porofilm.objective import family_objective
    from porofilm.optimize.sampler import SamplerSettings, make_sampler
    from porofilm.optimize.space import family_space

    space = family_space("membrane")
    objective = family_objective("membrane", steps=None, out_root=Path(tempfile.mkdtemp()), scenario="quick")
    rng = np.random.default_rng(0)
    designs = [space.from_uniform(u) for u in rng.random((n_observations, space.dim))]
    values = np.array([0.0 if not objective.feasible(d) else 300 + 50 * d["d_bar"] + rng.normal(0, 20) for d in designs])
    out = {}
    for label, feasible in (("porofilm", None), ("porofilm-feasible", objective.feasible)):
        sampler = make_sampler(space, SamplerSettings(), 0, feasible=feasible)
        units = np.array([sampler.unit_of(d) for d in designs])
        wall, cpu = [], []
        for k in range(repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            sampler.propose(n_observations + k, units, values)
            wall.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
        out[label] = (float(np.median(wall)), float(np.median(cpu)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--evals", type=int, default=40)
    parser.add_argument("--n-init", type=int, default=10)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--variant", action="append", default=[], help="NAME=JSON: a porofilm method with changed settings")
    parser.add_argument("--record", default=None)
    parser.add_argument("--table-only", action="store_true")
    parser.add_argument("--summary", default=None, help="JSON file for the summary (docs/results/render.py reads it)")
    parser.add_argument("--large", type=int, default=0,
                        help="only time one proposal with this many observations on the membrane's family space")
    args = parser.parse_args()
    if args.large:
        with torch_threads(1):
            timings = time_large(args.large)
        for label, (wall, cpu) in timings.items():
            print(f"{label:<18} {wall:6.2f} s ({cpu:.2f} CPU-s) for one proposal with {args.large} observations")
        if args.summary:
            Path(args.summary).write_text(json.dumps({"observations": args.large, "seconds": {
                label: {"wall": wall, "cpu": cpu} for label, (wall, cpu) in timings.items()}}, indent=1) + "\n")
        return
    warnings.simplefilter("ignore")
    problem = TableProblem()
    if problem.missing():  # not an error of the benchmark: its input is still being measured
        print(f"{TABLE} lacks {len(problem.missing())} of the 135 designs: measure them first "
              "(docs/results/bo-real-objective/measure.py)", file=sys.stderr)
        return
    records = read_records(args.record, args.evals, args.n_init)
    if args.table_only:
        print_table(records, problem)
        if args.summary:
            blocked = sum(problem.runs["blocked"].values())
            Path(args.summary).write_text(json.dumps({
                "methods": summary(records, problem), "best_mean": -problem.minimum, "tolerance": problem.tolerance,
                "seeds_per_design": sorted({len(v) for v in problem.runs["values"].values()}),
                "blocked_designs": blocked, "designs": len(problem.designs)}, indent=1, sort_keys=True) + "\n")
        return
    runners = {m: RUNNERS[m] for m in args.methods if m in RUNNERS}
    require_peer_packages(runners)
    if "porofilm" in args.methods:
        runners["porofilm"] = run_porofilm
    if "porofilm-feasible" in args.methods:
        runners["porofilm-feasible"] = lambda p, s, i, e: run_porofilm(p, s, i, e, feasible=p.feasible)
    for spec in args.variant:
        name, _, text = spec.partition("=")
        settings = json.loads(text)
        told = settings.pop("feasible", False)
        runners[name] = lambda p, s, i, e, v=settings, t=told: run_porofilm(p, s, i, e, v, feasible=p.feasible if t else None)
    with torch_threads(1):
        for seed in range(args.seeds):
            for method, run in runners.items():
                if (problem.name, method, seed) in records:
                    continue
                designs, values, times = run(problem, seed, args.n_init, args.evals)
                r = record_of(problem, method, seed, args.n_init, args.evals, designs, values, times)
                r["blocked"] = [not problem.feasible(d) for d in designs]
                records[(problem.name, method, seed)] = r
                if args.record:
                    with open(args.record, "a") as handle:
                        handle.write(json.dumps(r) + "\n")
    print_table(records, problem)


if __name__ == "__main__":
    main()
