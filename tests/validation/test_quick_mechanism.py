"""The quick scenario keeps the paper's mechanism (docs/reproduction.md, "The quick scale"):
unconfined growth starves below the material region, while cells in the open pores of a membrane
are pushed up through them into fresh nutrient and fill the objective region.

By default one seed of each; ``-m validation`` runs three.
"""

import pytest

from porofilm.run_directory import prepare, with_overrides
from porofilm.scenario import load_scenario


def _objective_counts(seeds, **design):
    counts = []
    for seed in seeds:
        scenario = with_overrides(load_scenario("quick"), seed=seed, **design)
        counts.append(prepare(scenario, None).run().n_bio)
    return counts


def _check_open_membrane_beats_unconfined(seeds):
    membrane = _objective_counts(seeds, family="membrane", n_unit=4, d_bar=0.5)
    unconfined = _objective_counts(seeds, family="unconfined")
    # measured over seeds 1-3 (docs/results/quick-mechanism): membrane 476 / 253 / 324, unconfined 0 / 0 / 0
    assert min(membrane) > 100
    assert max(unconfined) < 0.05 * min(membrane)


def test_open_membrane_fills_the_objective_region_where_unconfined_growth_does_not():
    _check_open_membrane_beats_unconfined([1])


@pytest.mark.validation
def test_open_membrane_fills_the_objective_region_over_three_seeds():
    _check_open_membrane_beats_unconfined([1, 2, 3])
