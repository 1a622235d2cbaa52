"""porofilm's rigid-sphere scaffold contact against NUFEB v1's frozen-particle scaffolds.

The reference is docs/results/nufeb-scaffold/nufeb.csv: NUFEB v1 runs of the 25 x 25 x 50 um
column (250 HET, NUFEB-mode settings of the seed study) with each design's scaffold built from
rigid 0.5 um spheres on a 0.4 um lattice, several seeds (docs/reproduction.md section 2 says
how they were made). porofilm runs the same designs (docs/results/measure_designs.py); for each
observable, porofilm's range over its seeds must meet NUFEB's range over its seeds, both widened
by ``SLACK`` (a share of NUFEB's largest value, plus 5 particles for the region counts): the
membrane in particular is chaotic once cells break through its pores (porofilm's seeds span a
factor of three in the objective region at step 15000). By default the lattice runs seed 1 to
step 7000 and the membrane seeds 1-3 to step 5000; ``-m validation`` runs every design over
the seeds of docs/results/measure_designs.py (``seeds_of``: 3 to 12 per design) to step 15000.
"""

import csv
import importlib.util
from collections import defaultdict
from pathlib import Path

import pytest

from porofilm.run_directory import prepare

RESULTS = Path(__file__).parents[2] / "docs" / "results"
SLACK = {"het": 0.03, "eps": 0.04, "zmax_um": 0.10, "n_material": 0.15, "n_objective": 0.15}


def _measure_module():
    spec = importlib.util.spec_from_file_location("measure_designs", RESULTS / "measure_designs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _reference():
    ranges = defaultdict(lambda: defaultdict(list))
    with open(RESULTS / "nufeb-scaffold" / "nufeb.csv") as handle:
        for row in csv.DictReader(handle):
            for quantity in SLACK:
                ranges[(row["design"], int(row["step"]))][quantity].append(float(row[quantity]))
    return ranges


def _porofilm(design, seeds, until):
    measure = _measure_module()
    values = defaultdict(lambda: defaultdict(list))
    steps = [s for s in measure.SETS["nufeb-scaffold"]["steps"] if s <= until]
    for seed in seeds:
        simulation = prepare(measure.set_scenario("nufeb-scaffold", "nufeb", design, seed), None)
        for step in steps:
            simulation.run(until_step=step)
            for quantity, value in measure.current_observables(simulation).items():
                values[step][quantity].append(value)
    return values


def _check(design, seeds, until):
    reference = _reference()
    measured = _porofilm(design, seeds, until)
    for step, quantities in measured.items():
        for quantity, values in quantities.items():
            nufeb = reference[(design, step)][quantity]
            width = SLACK[quantity] * max(max(nufeb), 1.0) + (5 if quantity.startswith("n_") else 0)
            assert min(values) - width <= max(nufeb) and min(nufeb) - width <= max(values), (
                f"{design} step {step} {quantity}: porofilm {values}, NUFEB {nufeb}"
            )


def test_lattice_matches_nufeb_to_step_7000():
    _check("lattice", [1], 7000)


def test_membrane_matches_nufeb_to_step_5000():
    _check("membrane", [1, 2, 3], 5000)


@pytest.mark.validation
@pytest.mark.parametrize("design", ["membrane", "lattice", "spheres", "unconfined"])
def test_scaffold_runs_match_nufeb_over_their_seeds(design):
    _check(design, _measure_module().seeds_of("nufeb-scaffold", design, "nufeb"), 15000)
