import numpy as np
import optuna
import pytest
import torch
from botorch.test_functions.multi_objective import BraninCurrin

from porofilm.errors import InputError
from porofilm.fronts import hypervolume, reference_point
from porofilm.optimize.pareto import ParetoSampler, ParetoSettings
from porofilm.optimize.space import DesignSpace, FloatParam, IntParam

BRANIN_CURRIN = BraninCurrin()
UNIT_SQUARE = DesignSpace((FloatParam("x0", 0.0, 1.0), FloatParam("x1", 0.0, 1.0)))
REFERENCE = (18.0, 6.0)  # BoTorch's reference point of the problem, whose front has hypervolume 59.36
LIGHT = {"raw_samples": 256, "n_restarts": 3, "mc_samples": 64}


def branin_currin(trial):
    x = torch.tensor([[trial.suggest_float("x0", 0.0, 1.0), trial.suggest_float("x1", 0.0, 1.0)]],
                     dtype=torch.float64)
    y = BRANIN_CURRIN(x)[0]
    return float(y[0]), float(y[1])


def front_share(seed: int, trials: int, **settings) -> float:
    sampler = ParetoSampler(UNIT_SQUARE, ParetoSettings(n_init=8, noisy=False, **settings), seed=seed)
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    study.optimize(branin_currin, n_trials=trials)
    values = np.array([t.values for t in study.trials])
    return hypervolume(values, REFERENCE, ["minimize", "minimize"]) / BRANIN_CURRIN._max_hv


def test_hypervolume_of_known_fronts():
    # one point dominating a 2 x 3 box, then two boxes (2 x 1 and 1 x 3, overlapping in 1 x 1)
    # and a dominated point
    assert hypervolume([[1.0, 1.0]], (3.0, 4.0), ["minimize", "minimize"]) == pytest.approx(6.0)
    assert hypervolume([[1.0, 3.0], [2.0, 1.0], [2.5, 3.5]], (3.0, 4.0), ["minimize", "minimize"]) == pytest.approx(
        2.0 + 3.0 - 1.0)
    assert hypervolume([[5.0, 2.0]], (3.0, 1.0), ["maximize", "maximize"]) == pytest.approx(2.0)
    assert hypervolume([[5.0, 2.0]], (6.0, 1.0), ["maximize", "maximize"]) == 0.0


@pytest.mark.parametrize("rows", [1, 2, 7, 30])
def test_inferred_reference_point_is_botorchs_rule_in_either_direction(rows):
    from botorch.utils.multi_objective.hypervolume import infer_reference_point
    from botorch.utils.multi_objective.pareto import is_non_dominated

    y = np.random.default_rng(rows).normal(size=(rows, 3)) * [1.0, 100.0, 0.01]
    y[-1, 2] = y[0, 2] if rows > 1 else y[-1, 2]
    t = torch.as_tensor(y, dtype=torch.float64)
    expected = infer_reference_point(t[is_non_dominated(t)]).numpy()
    assert reference_point(y, ["maximize"] * 3) == pytest.approx(expected, rel=1e-12)
    # minimizing an objective is maximizing its negative: y * signs to minimize, maximize, minimize
    directions = ["minimize", "maximize", "minimize"]
    signs = np.array([-1.0, 1.0, -1.0])
    assert reference_point(y * signs, directions) == pytest.approx(expected * signs, rel=1e-12)


def test_a_front_of_one_point_keeps_a_reference_point_below_it():
    point = reference_point([[0.0, 5.0], [-1.0, 4.0]], ["maximize", "maximize"])
    assert np.all(point < [0.0, 5.0]) and point[1] == pytest.approx(4.5)


def test_branin_currin_front_is_found_in_25_evaluations():
    assert front_share(seed=0, trials=25, **LIGHT) > 0.9


@pytest.mark.validation
def test_branin_currin_front_within_5_percent_after_40_evaluations():
    shares = [front_share(seed, 40) for seed in range(5)]
    assert np.median(shares) > 0.95


def test_known_constraint_is_never_proposed_and_proposals_repeat():
    space = DesignSpace((IntParam("n_unit", 1, 15), FloatParam("d_bar", 0.1, 0.9)))

    def feasible(design):  # e.g. a printer's smallest feature: the wall a (1 - D) with a = 50 / N um
        return 50.0 / design["n_unit"] * (1.0 - design["d_bar"]) >= 2.0

    def objective(trial):
        n, d = trial.suggest_int("n_unit", 1, 15), trial.suggest_float("d_bar", 0.1, 0.9)
        return n * d, (1.0 - d) ** 2 + 0.01 * n  # more of the first, less of the second

    designs = []
    for _ in range(2):
        sampler = ParetoSampler(space, ParetoSettings(n_init=4, **LIGHT), seed=3, feasible=feasible)
        study = optuna.create_study(directions=["maximize", "minimize"], sampler=sampler)
        study.optimize(objective, n_trials=10)
        designs.append([dict(t.params) for t in study.trials])
        assert all(feasible(t.params) for t in study.trials)
        assert [t.user_attrs["phase"] for t in study.trials].count("bo") == 6
    assert designs[0] == designs[1]


def test_single_objective_study_is_refused():
    study = optuna.create_study(sampler=ParetoSampler(UNIT_SQUARE))
    with pytest.raises(InputError, match="two or more objectives"):
        study.optimize(lambda t: t.suggest_float("x0", 0, 1) + t.suggest_float("x1", 0, 1), n_trials=1)


def test_settings_are_validated():
    with pytest.raises(InputError, match="reference_point"):
        ParetoSettings(reference_point=(1.0,))
    with pytest.raises(InputError, match="mc_samples"):
        ParetoSettings(mc_samples=1)
