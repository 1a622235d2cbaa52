"""porofilm's samplers in plain Optuna code: the same designs as porofilm's own study loop."""

import optuna
import pytest
from objectives import SlowBranin
from optuna.trial import TrialState

from porofilm.errors import InputError
from porofilm.optimize import optimize
from porofilm.optimize.executors import ProcessExecutor
from porofilm.optimize.sampler import BayesianSampler, SamplerSettings, SeedRecipeSampler
from porofilm.optimize.benchmark_problems import BRANIN_MI_MINIMUM, branin, objective_space

SPACE = objective_space("branin-mi")
optuna.logging.set_verbosity(optuna.logging.WARNING)


def branin_mi(trial: optuna.Trial) -> float:
    n_unit = trial.suggest_int("n_unit", 1, 15)
    d_bar = trial.suggest_float("d_bar", 0.0, 15.0)
    return float(branin(n_unit - 6.0, d_bar))


def _designs(trials):
    return [(t.number, t.params, t.value, t.user_attrs["phase"]) for t in trials]


def test_plain_optuna_study_proposes_the_designs_of_porofilms_loop():
    sampler = BayesianSampler(SPACE, SamplerSettings(n_init=8, noisy=False), seed=3)
    study = optuna.create_study(sampler=sampler, direction="minimize")
    study.optimize(branin_mi, n_trials=30)
    loop = optimize(SlowBranin(), SPACE, 30, seed=3, direction="minimize", noisy=False, n_init=8)
    assert _designs(study.trials) == _designs(loop.trials)
    assert [t.user_attrs["phase"] for t in study.trials] == ["sobol"] * 8 + ["bo"] * 22
    assert all(isinstance(t.params["n_unit"], int) for t in study.trials)
    assert study.best_value - BRANIN_MI_MINIMUM < 0.05


def test_ask_and_tell_with_a_pending_trial_follows_the_loops_two_worker_schedule():
    sampler = BayesianSampler(SPACE, SamplerSettings(n_init=4, noisy=False), seed=11, concurrency=2)
    study = optuna.create_study(sampler=sampler, direction="minimize")

    def start():
        trial = study.ask()
        return trial, branin_mi(trial)  # its params are suggested now, its value told later

    running = [start(), start()]
    while running:
        study.tell(*running.pop(0))
        if len(study.trials) < 10:
            running.append(start())  # trial k - 1 is still running: a pending point
    assert all(t.state == TrialState.COMPLETE for t in study.trials)
    loop = optimize(SlowBranin(), SPACE, 10, seed=11, direction="minimize", noisy=False, n_init=4, executor=ProcessExecutor(2))
    assert _designs(study.trials) == _designs(loop.trials)
    designs = [tuple(t.params.values()) for t in study.trials]
    assert len(set(designs)) == len(designs)


def test_seed_recipe_sampler_records_the_relaxed_integer_and_matches_the_loop():
    sampler = SeedRecipeSampler(SPACE, SamplerSettings(acquisition="paper-ei", n_init=4, noisy=False), seed=2)
    study = optuna.create_study(sampler=sampler, direction="minimize")
    study.optimize(branin_mi, n_trials=7)
    for t in study.trials:
        relaxed = t.user_attrs["relaxed_n_unit"]
        assert 1.0 <= relaxed < 16.0 and t.params["n_unit"] == int(relaxed // 1)
    loop = optimize(SlowBranin(), SPACE, 7, acquisition="paper-ei", seed=2, direction="minimize", noisy=False, n_init=4)
    assert _designs(study.trials) == _designs(loop.trials)
    assert [t.user_attrs["relaxed_n_unit"] for t in study.trials] == [t.user_attrs["relaxed_n_unit"] for t in loop.trials]


def test_without_a_space_the_sampler_uses_the_studys_parameters_and_draws_the_rest():
    def objective(trial):
        kind = trial.suggest_categorical("kind", ["a", "b"])
        return branin_mi(trial) + (0.0 if kind == "a" else 1.0)

    def run():
        study = optuna.create_study(sampler=BayesianSampler(None, SamplerSettings(n_init=3, noisy=False), seed=4))
        study.optimize(objective, n_trials=5)
        return study

    first, second = run(), run()
    assert [t.params for t in first.trials] == [t.params for t in second.trials]
    assert "phase" not in first.trials[0].user_attrs  # nothing finished yet: drawn at random
    assert [t.user_attrs.get("phase") for t in first.trials[1:]] == ["sobol", "sobol", "bo", "bo"]
    assert all(1 <= t.params["n_unit"] <= 15 and t.params["kind"] in ("a", "b") for t in first.trials)


def test_each_sampler_takes_only_its_own_acquisitions():
    with pytest.raises(InputError, match="acquisition"):
        BayesianSampler(SPACE, SamplerSettings(acquisition="paper-ei"))
    with pytest.raises(InputError, match="acquisition"):
        SeedRecipeSampler(SPACE, SamplerSettings(acquisition="logei"))
    with pytest.raises(InputError, match="concurrency"):
        BayesianSampler(SPACE, concurrency=0)
