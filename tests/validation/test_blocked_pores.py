"""Pores narrower than a cell block the colony (SPEC section 9: the membrane at N = 15 gives 0
for D = 0.1 and not for D = 0.9). The quick scenario's 20 um box with N = 6 has the paper's
N = 15 unit cell (3.33 um), so its holes are the paper's: 0.33 um at D = 0.1, 3 um at D = 0.9.
"""

import pytest

from porofilm.run_directory import prepare, with_overrides
from porofilm.scenario import load_scenario


@pytest.mark.parametrize("d_bar, blocked", [(0.1, True), (0.9, False)])
def test_membrane_with_the_papers_n15_unit_cell(d_bar, blocked):
    scenario = with_overrides(load_scenario("quick"), family="membrane", n_unit=6, d_bar=d_bar, seed=4)
    simulation = prepare(scenario, None)
    assert simulation.scaffold.blocks_cell(scenario.cells.initial_diameter_m) == blocked
    summary = simulation.run()
    if blocked:
        assert summary.n_bio == 0
        assert simulation.last_row["max_z_m"] < scenario.regions.material_z_m[1]
    else:
        assert summary.n_bio > 20
