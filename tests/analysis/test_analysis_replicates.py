"""Table 1: the optimizers' best design, with a run shared by two studies (same design, same
seed) counted once."""

import dataclasses

import numpy as np

from porofilm.analysis.design_space import family_bounds
from porofilm.analysis.figure_data import best_designs_table
from porofilm.analysis.trace import StudyTrace


def _trace(name, values, seeds, d_bar=0.5):
    n = len(values)
    return StudyTrace(
        name=name, family="membrane", acquisition=name, objective=np.array(values, dtype=float),
        n_unit=np.full(n, 4), n_unit_raw=np.full(n, 4.0), d_bar=np.full(n, d_bar),
        bounds=family_bounds("membrane"), seeds=tuple(seeds), run_dirs=(None,) * n,
    )


def test_shared_runs_are_one_replicate():
    ei = _trace("ei", [100.0, 110.0], [1, 2])
    ucb = _trace("ucb", [100.0, 120.0], [1, 3])
    row = best_designs_table([ei, ucb], [])["rows"][0]
    assert row["replicates_n"] == 3
    assert sorted(row["replicates_seeds"]) == [1, 2, 3]
    assert row["replicates_mean"] == np.mean([100.0, 110.0, 120.0])


def test_a_sweep_point_beating_the_optimizers_is_not_table_1s_design():
    study = _trace("ei", [100.0, 110.0], [1, 2])
    sweep = dataclasses.replace(_trace("sweep", [150.0], [0], d_bar=0.7), kind="characterization")
    replicates = dataclasses.replace(_trace("replicates", [90.0, 95.0], [7, 8]), kind="characterization")
    row = best_designs_table([study, sweep, replicates], [])["rows"][0]
    assert (row["d_bar"], row["best"]) == (0.5, 110.0)
    assert row["replicates_n"] == 4  # the replicates' runs of that design count too
    only_sweeps = best_designs_table([sweep], [])["rows"][0]
    assert (only_sweeps["d_bar"], only_sweeps["best"]) == (0.7, 150.0)
