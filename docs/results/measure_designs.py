"""porofilm's runs behind the tables of docs/reproduction.md that compare designs over seeds.

Sets:
  nufeb-scaffold   the comparison with NUFEB v1's frozen-particle scaffolds (section 2): the
                   25 x 25 x 50 um column of NUFEB's reference runs (250 HET, grid 15 x 15 x 30,
                   15000 steps, NUFEB-mode nutrients), four designs, both rigid-particle
                   contact laws, seeds 1-3 (under the default law: unconfined growth and
                   the lattice seeds 1-6, the sphere packing and the membrane 1-12);
  quick-mechanism  the quick scenario's mechanism (section 6): unconfined growth, an open
                   membrane (N 4, D 0.5: the paper's N 10 pitch) and a blocked one (N 6, D 0.1:
                   the paper's N 15, D 0.1), seeds 1-3;
  paper-scale      the paper's box (section 7): unconfined growth and an open membrane (N 10,
                   D 0.5), seeds 1-3.

Each run goes to RUNS/<set>/<law>-<design>-s<seed> on one kernel thread (finished runs are read
back; sets share design names such as unconfined growth but not their settings, so each set has
its own folder) and the observables at the recorded steps go to
docs/results/<set>/porofilm.csv: HET, EPS, total, highest centre (um), particles with centre z
in the material [12.5, 37.5) um and the objective [37.5, 50] um region.

    python docs/results/measure_designs.py nufeb-scaffold --runs /tmp/nufeb-scaffold-runs --jobs 2
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
MATERIAL = (12.5e-6, 37.5e-6)
SETS = {
    "nufeb-scaffold": {
        "designs": {"membrane": ("membrane", 5, 0.5), "lattice": ("lattice", 2, 0.4),
                    "spheres": ("spheres", 3, 0.9), "unconfined": ("unconfined", None, None)},
        "laws": ("nufeb", "nufeb-layers"),
        "steps": (5000, 7000, 10000, 12000, 15000),
        # the sphere packing's front is the closest comparison with NUFEB, and the membrane the
        # most chaotic: more seeds there
        "seeds": {"spheres": tuple(range(1, 13)), "unconfined": (1, 2, 3, 4, 5, 6),
                  "lattice": (1, 2, 3, 4, 5, 6), "membrane": tuple(range(1, 13))},
    },
    "quick-mechanism": {
        "designs": {"unconfined": ("unconfined", None, None), "open membrane": ("membrane", 4, 0.5),
                    "blocked membrane": ("membrane", 6, 0.1)},
        "laws": ("nufeb",),
        "steps": (5000, 7000, 10000, 12000),
    },
    "paper-scale": {
        "designs": {"unconfined": ("unconfined", None, None), "open membrane": ("membrane", 10, 0.5)},
        "laws": ("nufeb",),
        "steps": (5000, 7000, 10000, 12000, 15000),
    },
}
SEEDS = (1, 2, 3)


def seeds_of(name: str, design: str, law: str) -> tuple[int, ...]:
    """The seeds set ``name`` runs ``design`` on with ``law``: the set's own for its first law,
    else ``SEEDS``."""
    spec = SETS[name]
    if law != spec["laws"][0]:
        return SEEDS
    return spec.get("seeds", {}).get(design, SEEDS)


def set_scenario(name: str, law: str, design: str, seed: int):
    """The scenario of one run of set ``name``."""
    from porofilm.run_directory import with_overrides
    from porofilm.scenario import BoxSpec, GridSpec, load_scenario

    base = load_scenario("unconfined" if name == "paper-scale" else "quick")
    if name == "nufeb-scaffold":
        base = dataclasses.replace(
            base, name="nufeb-scaffold", steps=15000, box=BoxSpec(25e-6, 25e-6, 50e-6), grid=GridSpec((15, 15, 30)),
            inoculum=dataclasses.replace(base.inoculum, count=250),
        )
    base = dataclasses.replace(base, scaffold=dataclasses.replace(base.scaffold, contact=law))
    family, n_unit, d_bar = SETS[name]["designs"][design]
    return with_overrides(base, seed=seed, family=family, n_unit=n_unit, d_bar=d_bar)


def current_observables(simulation) -> dict:
    """The observables of a simulation now: HET, EPS, highest centre (um), particles with centre
    in the material and the objective region."""
    from porofilm.sim.state import HET

    state = simulation.state
    z = state.live("positions")[:, 2]
    species = state.live("species")
    objective = simulation.scenario.regions.objective_z_m
    return {
        "het": int((species == HET).sum()), "eps": int((species != HET).sum()),
        "zmax_um": float(z.max(initial=0.0)) * 1e6,
        "n_material": int(((z >= MATERIAL[0]) & (z < MATERIAL[1])).sum()),
        "n_objective": int(((z >= objective[0]) & (z <= objective[1])).sum()),
    }


def observables(run_dir: Path, steps) -> dict[int, dict]:
    """Per step of ``steps``: the observables, from the run's timeseries.csv and zprofile.csv."""
    rows = {int(r["step"]): r for r in csv.DictReader(open(run_dir / "timeseries.csv"))}
    profile: dict[int, list] = {}
    for r in csv.DictReader(open(run_dir / "zprofile.csv")):
        profile.setdefault(int(r["step"]), []).append(r)
    result = {}
    for step in steps:
        slices = profile[step]
        centre = np.array([0.5 * (float(s["z_lo_m"]) + float(s["z_hi_m"])) for s in slices])
        count = np.array([float(s["n_total"]) for s in slices])
        in_material = (centre >= MATERIAL[0]) & (centre < MATERIAL[1])
        row = rows[step]
        result[step] = {
            "het": int(float(row["n_het"])), "eps": int(float(row["n_eps"])),
            "total": int(float(row["n_total"])), "zmax_um": round(float(row["max_z_m"]) * 1e6, 3),
            "n_material": int(count[in_material].sum()), "n_objective": int(float(row["n_objective"])),
        }
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("set", choices=sorted(SETS))
    parser.add_argument("--runs", type=Path, required=True, help="folder for the run directories")
    parser.add_argument("--jobs", type=int, default=1, help="runs at once, each on one kernel thread")
    args = parser.parse_args()
    spec = SETS[args.set]
    fields = ["law", "design", "seed", "step", "het", "eps", "total", "zmax_um", "n_material", "n_objective"]
    runs = [(law, design, seed) for design, (family, _, _) in spec["designs"].items()
            for law in (spec["laws"] if family != "unconfined" else spec["laws"][:1])
            for seed in seeds_of(args.set, design, law)]

    def run_dir(law, design, seed):
        return args.runs / args.set / f"{law}-{design.replace(' ', '-')}-s{seed}"

    def simulate(run):
        law, design, seed = run
        code = (
            f"import sys; sys.path.insert(0, {str(HERE)!r}); import measure_designs as m; "
            f"from porofilm.run_directory import run_scenario; "
            f"run_scenario(m.set_scenario({args.set!r}, {law!r}, {design!r}, {seed}), "
            f"m.Path({str(run_dir(*run))!r}))"
        )
        subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})

    missing = [run for run in runs if not (run_dir(*run) / "summary.json").is_file()]
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        list(pool.map(simulate, missing))
    records = []
    for law, design, seed in runs:
        for step, values in observables(run_dir(law, design, seed), spec["steps"]).items():
            records.append({"law": law, "design": design, "seed": seed, "step": step, **values})
    out = HERE / args.set / "porofilm.csv"
    out.parent.mkdir(exist_ok=True)
    with open(out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(records)
    print(f"wrote {out} ({len(records)} rows)")


if __name__ == "__main__":
    main()
