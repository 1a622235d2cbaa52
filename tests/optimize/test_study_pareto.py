"""Studies of several objectives through porofilm's loop: values by name, constraints, attrs."""

from dataclasses import dataclass

import numpy as np
import optuna
import pytest
from optuna.trial import TrialState

from porofilm.errors import InputError
from porofilm.evaluation import EvaluationResult
from porofilm.optimize import optimize
from porofilm.optimize.benchmark_problems import BenchmarkObjective, currin, objective_space
from porofilm.optimize.constraints import parse_constraint
from porofilm.optimize.study import evaluation_seed

SPACE = objective_space("branin-currin")
BOTH_MINIMIZED = {"branin": "minimize", "currin": "minimize"}


def _trials(result):
    return [(t.number, t.state, t.params, t.values, t.user_attrs.get("seed"), t.user_attrs.get("phase"))
            for t in result.trials]


def _dominated(point, others):
    return any(np.all(o <= point) and np.any(o < point) for o in others)


def test_a_study_of_two_objectives_takes_its_values_by_name_and_repeats():
    result = optimize(BenchmarkObjective("branin-currin"), SPACE, 7, seed=3, objectives=BOTH_MINIMIZED,
                      noisy=False, n_init=5)
    trials = result.trials
    assert [t.state for t in trials] == [TrialState.COMPLETE] * 7
    for t in trials:
        assert t.values == [t.user_attrs["branin"], t.user_attrs["currin"]]
        assert t.values[1] == pytest.approx(currin(t.params["x0"], t.params["x1"]))
        assert t.user_attrs["seed"] == evaluation_seed(3, t.number)
        assert t.user_attrs["phase"] == ("sobol" if t.number < 5 else "bo")
    values = np.array([t.values for t in trials])
    front = {t.number for t in result.front}
    assert front == {i for i in range(7) if not _dominated(values[i], np.delete(values, i, axis=0))}
    assert result.best_params is None and np.isnan(result.best_value)
    attrs = result.study.user_attrs
    assert attrs["acquisition"] == "qlognehvi" and attrs["objectives"] == "branin:minimize,currin:minimize"
    assert attrs["reference_point"] == "inferred"
    again = optimize(BenchmarkObjective("branin-currin"), SPACE, 6, seed=3, objectives=BOTH_MINIMIZED,
                     noisy=False, n_init=5)
    assert _trials(again) == _trials(result)[:6]


@dataclass(frozen=True)
class Partial:
    """Gives only branin: a study that also names currin fails each trial."""

    def __call__(self, params, seed):
        return EvaluationResult(1.0, quantities={"branin": 1.0, "other": 2.0})


def test_a_missing_quantity_fails_the_trial_and_says_what_was_given():
    result = optimize(Partial(), SPACE, 2, objectives=BOTH_MINIMIZED, n_init=2)
    for t in result.trials:
        assert t.state == TrialState.FAIL
        assert t.user_attrs["error"] == "the objective gave no 'currin' (it gave: branin, other)"


@dataclass(frozen=True)
class KnownSum:
    """Branin-Currin whose x0 + x1 is known before evaluating (like a family's geometry);
    it records every design it is asked to evaluate."""

    def known_quantities(self, params):
        return {"x_sum": params["x0"] + params["x1"]}

    def __call__(self, params, seed):
        result = BenchmarkObjective("branin-currin")(params, seed)
        return EvaluationResult(result.value, quantities={**result.quantities, **self.known_quantities(params)})


def test_a_violated_known_constraint_is_never_proposed():
    constraint = parse_constraint("x_sum <= 0.8")
    result = optimize(KnownSum(), SPACE, 8, seed=1, objectives=BOTH_MINIMIZED, constraints=[constraint],
                      noisy=False, n_init=5)
    assert all(t.state == TrialState.COMPLETE for t in result.trials)
    assert all(t.params["x0"] + t.params["x1"] <= 0.8 for t in result.trials)
    plain = optimize(KnownSum(), SPACE, 5, seed=1, objectives=BOTH_MINIMIZED, noisy=False, n_init=5)
    assert any(t.params["x0"] + t.params["x1"] > 0.8 for t in plain.trials)  # the start would have gone there
    assert result.study.user_attrs["constraints"] == "x_sum <= 0.8"
    assert all(not t.constraints for t in result.trials)  # known ones hold by construction: nothing to record


def test_outcome_constraints_are_recorded_and_the_front_is_feasible():
    constraint = parse_constraint("currin <= 7")
    result = optimize(BenchmarkObjective("branin-currin"), SPACE, 8, seed=2, objectives=BOTH_MINIMIZED,
                      constraints=[constraint], noisy=False, n_init=5)
    for t in result.trials:
        assert t.constraints == {"currin <= 7": pytest.approx(t.values[1] - 7.0)}
    assert any(t.values[1] > 7.0 for t in result.trials), "the start should hold an infeasible design"
    assert result.front and all(t.values[1] <= 7.0 for t in result.front)


def test_the_pareto_history_appends_the_constraint_slacks():
    from porofilm.optimize.pareto import ParetoSampler

    result = optimize(BenchmarkObjective("branin-currin"), SPACE, 4, seed=2, objectives=BOTH_MINIMIZED,
                      constraints=[parse_constraint("currin <= 7")], n_init=4)
    sampler = ParetoSampler(SPACE, constraints=[parse_constraint("currin <= 7")])
    units, outcomes, pending = sampler.history(result.study, 4)
    assert units.shape == (4, 2) and outcomes.shape == (4, 3) and pending is None
    values = np.array([t.values for t in result.trials])
    assert np.allclose(outcomes[:, :2], -values) and np.allclose(outcomes[:, 2], 7.0 - values[:, 1])


def test_bad_goals_are_refused(tmp_path):
    objective = BenchmarkObjective("branin-currin")
    with pytest.raises(InputError, match="objectives"):
        optimize(objective, SPACE, 2, objectives={"branin": "minimize"})
    with pytest.raises(InputError, match="objectives.currin"):
        optimize(objective, SPACE, 2, objectives={"branin": "minimize", "currin": "lower"})
    with pytest.raises(InputError, match="several objectives"):
        optimize(objective, SPACE, 2, constraints=[parse_constraint("currin <= 7")])
    with pytest.raises(InputError, match="acquisition"):
        optimize(objective, SPACE, 2, objectives=BOTH_MINIMIZED, acquisition="logei")
    url = f"sqlite:///{tmp_path / 'study.db'}"
    optimize(objective, SPACE, 1, objectives=BOTH_MINIMIZED, storage=url, study_name="s", n_init=2)
    with pytest.raises(InputError, match="is to minimize, minimize"):
        optimize(objective, SPACE, 1, objectives={"branin": "maximize", "currin": "minimize"}, storage=url,
                 study_name="s")
    with pytest.raises(InputError, match="constraints"):
        optimize(objective, SPACE, 1, objectives=BOTH_MINIMIZED, storage=url, study_name="s",
                 constraints=[parse_constraint("currin <= 7")])
    with pytest.raises(InputError, match="reference_point"):
        optimize(objective, SPACE, 1, objectives=BOTH_MINIMIZED, storage=url, study_name="s",
                 reference_point=(300.0, 14.0))
    assert len(optuna.load_study(study_name="s", storage=url).trials) == 1
    optimize(objective, SPACE, 1, objectives=BOTH_MINIMIZED, storage=url, study_name="given", n_init=2,
             reference_point=(300.0, 14.0))
    assert optuna.load_study(study_name="given", storage=url).user_attrs["reference_point"] == "300.0,14.0"


def test_a_family_objective_knows_its_geometry_before_a_run(tmp_path):
    from porofilm.objective import family_objective
    from porofilm.optimize.space import family_space
    from porofilm.optimize.study import _split_constraints

    objective = family_objective("membrane", steps=10, out_root=tmp_path, scenario="quick")
    known = objective.known_quantities({"n_unit": 4, "d_bar": 0.5})  # a = 5 um, holes 2.5 um wide
    assert known["min_feature_m"] == pytest.approx(2.5e-6)
    assert known["solid_fraction"] == pytest.approx(1.0 - 16 * np.pi * 1.25e-6**2 / 20e-6**2)
    printable, grows = parse_constraint("min_feature_m >= 1e-6"), parse_constraint("n_bio >= 10")
    assert _split_constraints(objective, family_space("membrane"), (printable, grows)) == ((printable,), (grows,))
    assert not any(tmp_path.iterdir())


def test_the_cli_names_objectives_with_default_or_given_directions(tmp_path):
    from optimize_app import optimize_app
    from typer.testing import CliRunner

    args = ["optimize", "--objective", "branin-currin", "--objectives", "max:branin,currin", "--constraint",
            "currin <= 7", "--budget", "3", "--n-init", "3", "--out", str(tmp_path), "--quiet"]
    result = CliRunner().invoke(optimize_app(), args)
    assert result.exit_code == 0, result.output
    name = "branin-currin-branin-currin-seed0"
    study = optuna.load_study(study_name=name, storage=f"sqlite:///{tmp_path / name}.db")
    assert [d.name for d in study.directions] == ["MAXIMIZE", "MINIMIZE"]
    assert study.user_attrs["constraints"] == "currin <= 7" and len(study.trials) == 3
    assert all(set(t.constraints) == {"currin <= 7"} for t in study.trials)


_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from objectives import SlowBraninCurrin
from porofilm.optimize import optimize
from porofilm.optimize.benchmark_problems import objective_space

if __name__ == "__main__":
    optimize(SlowBraninCurrin(float(sys.argv[1])), objective_space("branin-currin"), 12, seed=4, storage=sys.argv[2],
             workers=2, objectives={{"branin": "minimize", "currin": "minimize"}}, noisy=False, n_init=4,
             study_name="front")
"""


def test_resume_after_sigkill_gives_the_same_front(tmp_path):
    from interrupt import kill_mid_study, start_script
    from objectives import SlowBraninCurrin

    from porofilm.optimize.executors import ProcessExecutor

    url = f"sqlite:///{tmp_path / 'study.db'}"
    run_again, process = start_script(tmp_path, _SCRIPT, "0.5", url)
    killed_with = kill_mid_study(process, "front", url, 6, transient=(KeyError, Exception), timeout_s=300.0)
    assert killed_with is not None, "the study should have been killed mid-way"
    before = optuna.load_study(study_name="front", storage=url).get_trials()
    assert any(t.state == TrialState.RUNNING for t in before)

    run_again("0.0", url)
    after = optuna.load_study(study_name="front", storage=url)
    reference = optimize(SlowBraninCurrin(), SPACE, 12, seed=4, objectives=BOTH_MINIMIZED, noisy=False, n_init=4,
                         executor=ProcessExecutor(2))
    assert [t.number for t in after.trials] == list(range(12))
    assert _trials(after) == _trials(reference)
    assert [(t.number, t.values) for t in after.best_trials] == [(t.number, t.values) for t in reference.front]


def test_the_family_geometry_cuts_a_design_at_mid_material_height():
    from porofilm.objective import FamilyGeometry
    from porofilm.scenario import load_scenario

    geometry = FamilyGeometry(load_scenario("quick"), resolution=200)
    design = {"n_unit": 4, "d_bar": 0.5}
    solid, extent, plane = geometry.slice("membrane", design)
    assert solid.shape == (200, 200) and extent == pytest.approx((0.0, 20.0, 0.0, 20.0)) and plane.startswith("z = 25.0 um")
    # a membrane's cut shows its holes: the solid share of the plane is its solid fraction
    assert solid.mean() == pytest.approx(geometry.quantities("membrane", design)["solid_fraction"], abs=0.01)
