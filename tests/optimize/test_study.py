import math
import textwrap

import optuna
import pytest
from objectives import NumbaThreads, SlowBranin, Troublesome
from optimize_app import optimize_app
from interrupt import kill_mid_study, start_script
from optuna.trial import TrialState
from typer.testing import CliRunner

from porofilm.errors import InputError
from porofilm.optimize import optimize
from porofilm.cpu import usable_threads
from porofilm.optimize.executors import ProcessExecutor
from porofilm.optimize.study import evaluation_seed
from porofilm.optimize.benchmark_problems import BRANIN_MI_MINIMUM, BenchmarkObjective, objective_space

SPACE = objective_space("branin-mi")


def _summary(trials):
    return [(t.number, t.state, t.params, t.value, t.user_attrs.get("seed"), t.user_attrs.get("phase")) for t in trials]


def test_sequential_study_finds_the_mixed_integer_optimum_and_records_trials():
    result = optimize(SlowBranin(), SPACE, 24, seed=5, direction="minimize", noisy=False, n_init=8)
    assert result.best_value - BRANIN_MI_MINIMUM < 0.05
    assert result.best_params["n_unit"] in (3, 9)
    assert [t.number for t in result.trials] == list(range(24))
    for t in result.trials:
        assert t.state == TrialState.COMPLETE
        assert t.user_attrs["seed"] == evaluation_seed(5, t.number)
        assert t.user_attrs["phase"] == ("sobol" if t.number < 8 else "bo")
        assert t.user_attrs["run_dir"] == f"runs/{t.user_attrs['seed']}"
        assert t.user_attrs["wall_s"] >= 0 and t.user_attrs["host"]
        assert isinstance(t.params["n_unit"], int)
    attrs = result.study.user_attrs
    assert attrs["acquisition"] == "logei" and attrs["seed"] == 5 and attrs["direction"] == "minimize"
    # Same seed, same study; another seed, another Sobol start.
    again = optimize(SlowBranin(), SPACE, 12, seed=5, direction="minimize", noisy=False, n_init=8)
    assert _summary(again.trials) == _summary(result.trials[:12])
    other = optimize(SlowBranin(), SPACE, 3, seed=6, direction="minimize", noisy=False, n_init=8)
    assert other.trials[0].params != result.trials[0].params


def test_failures_become_fail_trials_and_the_study_goes_on():
    result = optimize(
        Troublesome(hang_s=60.0),
        SPACE,
        16,
        seed=2,
        direction="minimize",
        noisy=False,
        n_init=6,
        workers=2,
        timeout_s=4.0,
    )
    trials = result.trials
    assert len(trials) == 16
    errors = {t.number: t.user_attrs.get("error") for t in trials if t.state == TrialState.FAIL}
    assert errors, "the objective fails on a third of the space"
    for t in trials:
        if t.params["d_bar"] < 5.0:
            assert t.state == TrialState.FAIL and "mesh failed" in t.user_attrs["error"]
        elif t.params["n_unit"] == 14:
            assert t.state == TrialState.FAIL and "nan" in t.user_attrs["error"]
        elif t.params["n_unit"] == 15:
            assert t.state == TrialState.FAIL and "timed out" in t.user_attrs["error"]
        else:
            assert t.state == TrialState.COMPLETE and t.value is not None
    assert sum(t.state == TrialState.COMPLETE for t in trials) >= 5
    assert result.best_params["d_bar"] >= 5.0


_SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from objectives import SlowBranin
    from porofilm.optimize import optimize
    from porofilm.optimize.benchmark_problems import objective_space

    if __name__ == "__main__":
        optimize(SlowBranin(float(sys.argv[1])), objective_space("branin-mi"), 14, seed=11, storage=sys.argv[2],
                 workers=2, direction="minimize", noisy=False, n_init=4, study_name="resume")
    """
)


def test_resume_after_sigkill_continues_the_study_exactly(tmp_path):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    run_again, process = start_script(tmp_path, _SCRIPT, "0.4", url)
    killed_with = kill_mid_study(process, "resume", url, 6, transient=(KeyError, Exception))
    assert killed_with is not None, "the study should have been killed mid-way"
    before = {t.number: t for t in optuna.load_study(study_name="resume", storage=url).get_trials()}
    assert any(t.state == TrialState.RUNNING for t in before.values())

    run_again("0.0", url, timeout=180)
    after = optuna.load_study(study_name="resume", storage=url).get_trials()
    assert [t.number for t in after] == list(range(14))
    assert all(t.state == TrialState.COMPLETE for t in after)
    for number, old in before.items():
        if old.state == TrialState.COMPLETE:  # kept, not evaluated again
            assert after[number].datetime_complete == old.datetime_complete
        if old.params:  # a trial killed while its design was proposed has none yet
            assert after[number].params == old.params
            assert after[number].user_attrs["seed"] == old.user_attrs["seed"]

    reference = optimize(
        SlowBranin(), SPACE, 14, seed=11, direction="minimize", noisy=False, n_init=4, executor=ProcessExecutor(2)
    )
    assert _summary(after) == _summary(reference.trials)


def test_cli_runs_and_resumes_a_test_study(tmp_path):
    runner = CliRunner()
    args = ["optimize", "--objective", "branin", "--budget", "6", "--n-init", "4", "--out", str(tmp_path), "--quiet"]
    first = runner.invoke(optimize_app(), args)
    assert first.exit_code == 0, first.output
    url = f"sqlite:///{tmp_path / 'branin-logei-seed0.db'}"
    study = optuna.load_study(study_name="branin-logei-seed0", storage=url)
    assert len(study.trials) == 6
    attrs = study.user_attrs
    assert attrs["family"] == "branin" and attrs["objective_kind"] == "test" and attrs["steps"] is None
    assert attrs["direction"] == "minimize" and study.direction == optuna.study.StudyDirection.MINIMIZE
    first_trials = _summary(study.trials)
    args[4] = "9"
    second = runner.invoke(optimize_app(), args)
    assert second.exit_code == 0, second.output
    study = optuna.load_study(study_name="branin-logei-seed0", storage=url)
    assert len(study.trials) == 9 and _summary(study.trials)[:6] == first_trials
    f = BenchmarkObjective("branin")
    for t in study.trials:
        assert t.value == pytest.approx(f(t.params, 0))


@pytest.mark.parametrize(
    "extra",
    [
        ["--objective", "branin", "--acquisition", "pi"],
        ["--objective", "branin", "--budget", "0"],
        ["--objective", "rosenbrock"],
        ["--family", "foam"],
        [],
        ["--objective", "branin", "--family", "membrane"],
        ["--objective", "branin", "--workers", "0"],
    ],
)
def test_cli_bad_input_raises_input_error(tmp_path, extra):
    result = CliRunner().invoke(optimize_app(), ["optimize", *extra, "--out", str(tmp_path), "--quiet"])
    assert isinstance(result.exception, InputError), result.output


def test_resuming_with_another_acquisition_is_refused(tmp_path):
    url = f"sqlite:///{tmp_path / 's.db'}"
    optimize(SlowBranin(), SPACE, 2, seed=0, storage=url, study_name="s", direction="minimize", n_init=2)
    with pytest.raises(InputError, match="acquisition"):
        optimize(SlowBranin(), SPACE, 3, acquisition="ucb", seed=0, storage=url, study_name="s", direction="minimize")
    assert math.isfinite(optuna.load_study(study_name="s", storage=url).best_value)


def test_local_workers_share_the_cores_among_their_numba_threads():
    executor = ProcessExecutor(2)
    assert executor.threads_per_worker == max(1, usable_threads() // 2)
    try:
        for key in range(2):
            executor.submit(key, NumbaThreads(), {"n_unit": 1, "d_bar": 0.0}, key)
        outcomes = []
        while len(outcomes) < 2:
            outcomes += executor.poll(timeout=60)
    finally:
        executor.close()
    assert [outcome.value for _, outcome in outcomes] == [float(executor.threads_per_worker)] * 2
    with pytest.raises(InputError, match="threads_per_worker"):
        ProcessExecutor(2, threads_per_worker=0)


@pytest.mark.parametrize("acquisition", ["logei", "paper-ei"])
def test_a_trial_killed_while_its_design_was_proposed_gets_that_design_on_resume(tmp_path, acquisition):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    kwargs = dict(acquisition=acquisition, seed=4, direction="minimize", noisy=False, n_init=3, study_name="s")
    optimize(SlowBranin(), SPACE, 5, storage=url, **kwargs)
    study = optuna.load_study(study_name="s", storage=url)
    study.ask()  # trial 5 RUNNING without params, as when the optimizer dies inside the proposal
    assert study.trials[5].state == TrialState.RUNNING and not study.trials[5].params
    resumed = optimize(SlowBranin(), SPACE, 7, storage=url, **kwargs)
    reference = optimize(SlowBranin(), SPACE, 7, **{**kwargs, "study_name": None})
    assert _summary(resumed.trials) == _summary(reference.trials)
    relaxed = [t.user_attrs.get("relaxed_n_unit") for t in resumed.trials]
    assert relaxed == [t.user_attrs.get("relaxed_n_unit") for t in reference.trials]
