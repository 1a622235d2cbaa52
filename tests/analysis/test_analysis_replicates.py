"""Table 1 counts a run shared by two studies (same design, same seed) once."""

import numpy as np

from porofilm.analysis.design_space import family_bounds
from porofilm.analysis.figure_data import best_designs_table
from porofilm.analysis.trace import StudyTrace


def _trace(name, values, seeds):
    n = len(values)
    return StudyTrace(
        name=name, family="membrane", acquisition=name, objective=np.array(values, dtype=float),
        n_unit=np.full(n, 4), n_unit_raw=np.full(n, 4.0), d_bar=np.full(n, 0.5),
        bounds=family_bounds("membrane"), seeds=tuple(seeds), run_dirs=(None,) * n,
    )


def test_shared_runs_are_one_replicate():
    ei = _trace("ei", [100.0, 110.0], [1, 2])
    ucb = _trace("ucb", [100.0, 120.0], [1, 3])
    row = best_designs_table([ei, ucb], [])["rows"][0]
    assert row["replicates_n"] == 3
    assert sorted(row["replicates_seeds"]) == [1, 2, 3]
    assert row["replicates_mean"] == np.mean([100.0, 110.0, 120.0])
