import numpy as np
import pytest
from analysis_fixtures import add_family_study, write_run

from porofilm.analysis.figure_data import particle_histories, z_profiles
from porofilm.analysis.run_results import read_run, recorded_profile_steps, z_slice_counts
from porofilm.analysis.trace import find_optimization_studies, load_study
from porofilm.errors import InputError


def test_study_is_read_in_order_and_failures_counted(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    _, values = add_family_study(storage, "lattice-ei", "ei", seed=5, count=30, failures=3)
    trace = load_study(storage, "lattice-ei")
    assert trace.size == 30 and trace.n_failed == 3
    assert np.allclose(trace.objective, values)
    assert trace.family == "lattice" and trace.acquisition == "ei" and trace.seed == 5
    assert list(trace.trial_numbers) == sorted(trace.trial_numbers)
    assert trace.bounds.d_max == 0.5
    assert all(isinstance(s, int) for s in trace.seeds)
    assert trace.objective[trace.best_index()] == values.max()


def test_unknown_study_names_the_storage(tmp_path):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    add_family_study(storage, "a", "ei", seed=1, count=3)
    with pytest.raises(InputError, match="study_name = 'b'"):
        load_study(storage, "b")
    assert find_optimization_studies(storage) == ["a"]


def test_run_outputs_give_particle_history_and_z_slices(tmp_path):
    run = read_run(write_run(tmp_path / "run", growth=1.5))
    assert list(recorded_profile_steps(run)) == [6000, 12000]
    chosen, centres, counts = z_slice_counts(run, 11000)
    assert chosen == 12000
    assert centres.shape == (100,) and counts.shape == (100,)
    assert centres[0] == pytest.approx(2.5e-7) and centres[-1] == pytest.approx(49.75e-6)
    assert counts[0] == 1200 and counts[-1] == 12
    (label, step, total), = particle_histories([run])
    assert total[0] == 1000 and total[-1] == round(1000 * np.exp(1.5))
    assert "lattice N=4" in label
    (_, chosen, _, counts), = z_profiles([run], 6100)
    assert chosen == 6000 and counts.sum() == 6 * 5050
    assert [kind for kind, _, _ in run.images] == ["render", "slice"]


def test_a_directory_without_summary_is_rejected(tmp_path):
    with pytest.raises(InputError, match="summary.json"):
        read_run(tmp_path)
