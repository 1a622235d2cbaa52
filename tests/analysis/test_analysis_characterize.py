import numpy as np
import optuna
import pytest
from analysis_fixtures import smooth_objective

from porofilm.analysis.characterize import characterize
from porofilm.analysis.figure_data import characterization_data
from porofilm.analysis.trace import find_characterization_studies
from porofilm.errors import InputError
from porofilm.evaluation import EvaluationResult


def noisy_objective(params, seed):
    noise = np.random.default_rng(seed).normal(0.0, 100.0)
    return EvaluationResult(smooth_objective(params["n_unit"], params["d_bar"]) + noise,
                            {"run_dir": f"runs/{params['n_unit']}-{seed}"})


def test_sweep_is_stored_as_a_characterization_study(tmp_path):
    storage = f"sqlite:///{tmp_path / 'c.db'}"
    study = characterize(noisy_objective, "lattice", {"d_bar": 0.4}, ("n_unit", [1, 4, 7]),
                         storage, "sweep-n", seed=10, replicates=3)
    assert study.user_attrs["kind"] == "characterization"
    assert study.user_attrs["fixed"] == {"d_bar": 0.4} and study.user_attrs["sweep"] == "n_unit"
    trials = study.get_trials()
    assert len(trials) == 9
    assert sorted({t.user_attrs["seed"] for t in trials}) == [10, 11, 12]
    assert all(t.params["d_bar"] == 0.4 for t in trials)
    assert trials[0].user_attrs["run_dir"] == "runs/1-10"
    (found,) = find_characterization_studies(storage, "lattice")
    assert find_characterization_studies(storage, "spheres") == []
    data = characterization_data(found, None)
    assert data.values.tolist() == [1, 4, 7]
    expected = [np.mean([smooth_objective(n, 0.4) + np.random.default_rng(s).normal(0, 100)
                         for s in (10, 11, 12)]) for n in (1, 4, 7)]
    assert np.allclose(data.mean, expected)
    assert np.all(data.std > 0)


def test_same_seed_gives_the_same_sweep(tmp_path):
    storage = f"sqlite:///{tmp_path / 'c.db'}"
    first = characterize(noisy_objective, "spheres", {"n_unit": 7}, ("d_bar", [0.6, 1.1]), storage, "a", seed=3)
    second = characterize(noisy_objective, "spheres", {"n_unit": 7}, ("d_bar", [0.6, 1.1]), storage, "b", seed=3)
    assert [t.value for t in first.trials] == [t.value for t in second.trials]


def test_failed_runs_are_recorded_and_skipped(tmp_path):
    storage = f"sqlite:///{tmp_path / 'c.db'}"

    def fragile(params, seed):
        if params["d_bar"] < 0.25:
            raise RuntimeError("pores too narrow")
        return 1000.0 * params["d_bar"]

    study = characterize(fragile, "membrane", {"n_unit": 15}, ("d_bar", [0.1, 0.2, 0.3]), storage, "m", seed=0)
    states = [t.state for t in study.trials]
    assert states.count(optuna.trial.TrialState.FAIL) == 2
    assert "pores too narrow" in study.trials[0].user_attrs["error"]
    (trace,) = find_characterization_studies(storage, "membrane")
    assert trace.size == 1 and trace.n_failed == 2 and trace.objective[0] == pytest.approx(300.0)


def test_a_sweep_called_again_runs_only_what_it_lacks(tmp_path):
    storage = f"sqlite:///{tmp_path / 'c.db'}"
    calls = []

    def counted(params, seed):
        calls.append((params["d_bar"], seed))
        if params["d_bar"] < 0.25 and len(calls) <= 2:
            raise RuntimeError("first try fails")
        return 1000.0 * params["d_bar"] + seed

    sweep = ("d_bar", [0.2, 0.3])
    characterize(counted, "membrane", {"n_unit": 15}, sweep, storage, "m", seed=0, replicates=2)
    assert len(calls) == 4
    # again, as the control sweep and a line through the best design along it are: only the
    # two failed runs are run again, and every run is held once
    study = characterize(counted, "membrane", {"n_unit": 15}, sweep, storage, "m", seed=0, replicates=2)
    assert calls[4:] == [(0.2, 0), (0.2, 1)]
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert sorted((t.params["d_bar"], t.user_attrs["seed"]) for t in complete) == [(0.2, 0), (0.2, 1), (0.3, 0), (0.3, 1)]


@pytest.mark.parametrize(
    ("fixed", "sweep", "match"),
    [
        ({"d_bar": 0.4}, ("d_bar", [0.2]), "must fix exactly n_unit"),
        ({"d_bar": 0.7}, ("n_unit", [1]), r"d_bar = 0.7 .*\[0.1, 0.5\]"),
        ({"d_bar": 0.4}, ("n_unit", [16]), "n_unit"),
        ({"d_bar": 0.4}, ("n_unit", []), "at least one"),
        ({"d_bar": 0.4}, ("height", [1]), "sweep"),
    ],
)
def test_bad_sweeps_raise_input_errors(tmp_path, fixed, sweep, match):
    with pytest.raises(InputError, match=match):
        characterize(noisy_objective, "lattice", fixed, sweep, f"sqlite:///{tmp_path / 'x.db'}", "x", seed=0)
