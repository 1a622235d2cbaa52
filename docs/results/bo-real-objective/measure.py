"""The simulator's ground truth at the quick scale: N_bio of every membrane design of a grid.

Grid: N_unit 1..15 x D in linspace(0.1, 0.9, 9) x seeds 1..3 of the ``quick`` scenario
(src/porofilm/scenarios/quick.toml, 12000 steps: the paper's mechanism in a 20 um column).
A design whose scaffold ``blocks_cell`` for the scenario's initial cell diameter (its
narrowest throat is narrower than any cell) is not simulated: its row has n_bio 0 and
blocked 1, as :func:`porofilm.objective.blocked_design` decides for the objective itself.

Rows go to table.csv beside this file as each run finishes (family, n_unit, d_bar, seed,
n_bio, n_het, n_eps, blocked, throat_um, sim_wall_s); rows already there are skipped, so an
interrupted measurement resumes where it stopped. Runs go to RUNS/membrane_n<N>_d<D>_s<seed>
(quick-membrane_... as porofilm.objective names them), each on one kernel thread, ``--workers``
at a time. Seeds are the outer loop, so a partial table covers the whole grid with seed 1 first.

    nice -n 19 python docs/results/bo-real-objective/measure.py --runs /tmp/bo-real-runs --workers 2
"""

from __future__ import annotations

import argparse
import csv
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
TABLE = HERE / "table.csv"
FAMILY = "membrane"
N_UNITS = tuple(range(1, 16))
D_BARS = tuple(round(float(d), 6) for d in np.linspace(0.1, 0.9, 9))
SEEDS = (1, 2, 3)
FIELDS = ("family", "n_unit", "d_bar", "seed", "n_bio", "n_het", "n_eps", "blocked", "throat_um", "sim_wall_s")


def measure(runs: str, n_unit: int, d_bar: float, seed: int) -> dict:
    """One row of the table: the quick scenario's membrane design run (or found blocked)."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    from porofilm.objective import blocked_design, family_objective
    from porofilm.run_directory import with_overrides
    from porofilm.scenario import load_scenario
    from porofilm.sim.scaffold_build import scaffold_for

    base = load_scenario("quick")
    params = {"n_unit": n_unit, "d_bar": d_bar}
    scaffold = scaffold_for(with_overrides(base, seed=seed, family=FAMILY, n_unit=n_unit, d_bar=d_bar))
    row = {"family": FAMILY, "n_unit": n_unit, "d_bar": d_bar, "seed": seed,
           "throat_um": round(scaffold.metrics().throat_diameter_m * 1e6, 4)}
    if blocked_design(base, FAMILY, params):
        return {**row, "n_bio": 0, "n_het": "", "n_eps": "", "blocked": 1, "sim_wall_s": 0.0}
    result = family_objective(FAMILY, steps=None, out_root=Path(runs), scenario=base)(params, seed)
    return {**row, "n_bio": int(result.value), "n_het": result.info["n_het"], "n_eps": result.info["n_eps"],
            "blocked": 0, "sim_wall_s": result.info["sim_wall_s"]}


def done_keys() -> set[tuple[int, float, int]]:
    """(n_unit, d_bar, seed) of the rows already in the table."""
    if not TABLE.is_file():
        return set()
    return {(int(r["n_unit"]), round(float(r["d_bar"]), 6), int(r["seed"])) for r in csv.DictReader(open(TABLE))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, required=True, help="folder for the run directories")
    parser.add_argument("--workers", type=int, default=2, help="runs at once, one process and thread each")
    args = parser.parse_args()
    done = done_keys()
    todo = [(n, d, s) for s in SEEDS for n in N_UNITS for d in D_BARS if (n, d, s) not in done]
    print(f"{len(done)} rows present, {len(todo)} to measure", flush=True)
    new_file = not TABLE.is_file()
    with open(TABLE, "a", newline="") as handle, ProcessPoolExecutor(args.workers) as pool:
        writer = csv.DictWriter(handle, fieldnames=FIELDS)
        if new_file:
            writer.writeheader()
        futures = [pool.submit(measure, str(args.runs), n, d, s) for n, d, s in todo]
        for future in as_completed(futures):
            row = future.result()
            writer.writerow(row)
            handle.flush()
            print(f"N {row['n_unit']} D {row['d_bar']} seed {row['seed']}: n_bio {row['n_bio']}"
                  f"{' (blocked)' if row['blocked'] else ''} {row['sim_wall_s']} s", flush=True)


if __name__ == "__main__":
    main()
