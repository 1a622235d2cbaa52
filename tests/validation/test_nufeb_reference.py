"""NUFEB-mode populations against NUFEB v1's own runs (SPEC section 9).

The default run stops at step 10000 of the simple-growth example; ``-m validation`` runs it to
step 40000 and runs the paper's unconfined box for 15000 steps. The references are single
stochastic runs, so the comparison allows 10 %.
"""

import pytest

from porofilm.scenario import load_scenario
from porofilm.sim.simulation import Simulation

SIMPLE_GROWTH = {  # step: (total, HET, EPS)
    10000: (4221, 2159, 2062),
    20000: (9139, 4753, 4386),
    40000: (21544, 11237, 10307),
}


def _rows_at(simulation, steps):
    rows = {}
    for step in steps:
        simulation.run(until_step=step)
        rows[step] = simulation.last_row
    return rows


def _check_population(row, reference):
    total, het, eps = reference
    assert row["n_total"] == pytest.approx(total, rel=0.10)
    assert row["n_het"] == pytest.approx(het, rel=0.10)
    assert row["n_eps"] == pytest.approx(eps, rel=0.10)


def test_simple_growth_matches_nufeb_to_step_10000():
    simulation = Simulation(load_scenario("nufeb-simple-growth"))
    first_division = None
    for step in range(100, 2001, 100):
        simulation.run(until_step=step)
        if first_division is None and simulation.last_row["divisions"] > 0:
            first_division = step
    assert 500 <= first_division <= 900  # NUFEB: first division near step 700
    rows = _rows_at(simulation, [10000])
    _check_population(rows[10000], SIMPLE_GROWTH[10000])


@pytest.mark.validation
def test_simple_growth_matches_nufeb_to_step_40000():
    simulation = Simulation(load_scenario("nufeb-simple-growth"))
    rows = _rows_at(simulation, sorted(SIMPLE_GROWTH))
    for step, reference in SIMPLE_GROWTH.items():
        _check_population(rows[step], reference)
    assert rows[40000]["mean_s"] == pytest.approx(2.95e-5, rel=0.10)
    assert rows[40000]["mean_o2"] == pytest.approx(9.0e-5, rel=0.10)


UNCONFINED = {  # NUFEB v1 on the paper's box, 1000 HET: step: (total, HET, EPS)
    5000: (7344, 4130, 3214),
    10000: (11088, 6119, 4969),
    15000: (15234, 8296, 6938),
}


def _unconfined_1000():
    from dataclasses import replace

    scenario = load_scenario("unconfined")
    return Simulation(replace(scenario, inoculum=replace(scenario.inoculum, count=1000)))


def test_unconfined_box_matches_nufeb_v1_to_step_5000():
    rows = _rows_at(_unconfined_1000(), [5000])
    _check_population(rows[5000], UNCONFINED[5000])


@pytest.mark.validation
def test_unconfined_box_matches_nufeb_v1_to_step_15000():
    rows = _rows_at(_unconfined_1000(), sorted(UNCONFINED))
    for step, reference in UNCONFINED.items():
        _check_population(rows[step], reference)
    final = rows[15000]
    assert final["mean_s"] == pytest.approx(3.39e-5, rel=0.10)
    assert final["mean_o2"] == pytest.approx(8.98e-5, rel=0.10)
    assert final["max_z_m"] == pytest.approx(22.9e-6, rel=0.10)
    assert final["n_objective"] == 0  # with NUFEB's settings nothing reaches z >= 37.5 um
