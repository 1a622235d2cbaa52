"""Known-infeasible designs: never proposed by the samplers, 0 without a run in the family objective."""

import pytest
import torch

from porofilm.errors import InputError
from porofilm.optimize import optimize
from porofilm.optimize.maximize import InfeasibleError, maximize_mixed
from porofilm.optimize.sampler import BayesianSampler, SamplerSettings, SeedRecipeSampler
from porofilm.optimize.benchmark_problems import branin, objective_space

SPACE = objective_space("branin-mi")  # minima at n_unit 3 and 9


def blocked(design):
    """A region shaped like the membrane's blocked corner, holding the minimum at n_unit 9."""
    return design["n_unit"] >= 8 and design["d_bar"] < 6.0


def feasible(design):
    return not blocked(design)


def branin_mi(design):
    return float(branin(design["n_unit"] - 6.0, design["d_bar"]))


def _run(sampler, trials):
    units, values, designs = [], [], []
    for k in range(trials):
        proposal = sampler.propose(k, torch.tensor(units, dtype=torch.float64).reshape(-1, 2).numpy(), values)
        designs.append(proposal.design)
        units.append(list(proposal.unit))
        values.append(-branin_mi(proposal.design))
    return designs


@pytest.mark.parametrize("cls, acquisition", [(BayesianSampler, "logei"), (SeedRecipeSampler, "paper-ei")])
def test_rejected_designs_are_never_proposed(cls, acquisition):
    settings = SamplerSettings(acquisition=acquisition, n_init=6, noisy=False)
    plain = cls(SPACE, settings, seed=5)
    sampler = cls(SPACE, settings, seed=5, feasible=feasible)
    designs = _run(sampler, 12)
    assert not any(blocked(d) for d in designs)
    # The start is the feasible subsequence of the plain Sobol sequence, in order.
    sequence = [plain.sobol_point(k).design for k in range(64)]
    assert [d for d in sequence if feasible(d)][:6] == designs[:6]
    assert any(blocked(d) for d in sequence[:6])  # the plain start would have spent runs there
    assert min(branin_mi(d) for d in designs[6:]) < min(branin_mi(d) for d in designs[:6])  # it still searches


def test_a_sampler_that_finds_no_feasible_design_says_so():
    sampler = BayesianSampler(SPACE, SamplerSettings(n_init=2), seed=0, feasible=lambda design: False)
    with pytest.raises(InputError, match="accepts fewer than 1"):
        sampler.sobol_point(0)
    with pytest.raises(InputError, match="callable"):
        BayesianSampler(SPACE, feasible=3)


def test_acquisition_search_over_nothing_feasible_raises():
    def acquisition(x):
        return -x.sum(dim=(-1, -2))

    bounds = torch.tensor([[0.0, 0.0], [1.0, 1.0]], dtype=torch.float64)
    grid = torch.linspace(0, 1, 5, dtype=torch.float64).reshape(-1, 1)
    x, _ = maximize_mixed(acquisition, bounds, (0,), grid, raw_samples=64,
                          feasible=lambda x: x[:, 0] > 0.3)  # the unconstrained maximizer is at 0
    assert float(x[0]) == pytest.approx(0.5) and float(x[1]) == pytest.approx(0.0)
    with pytest.raises(InfeasibleError):
        maximize_mixed(acquisition, bounds, (0,), grid, raw_samples=64, feasible=lambda x: x[:, 0] > 2.0)


class Membrane:
    """A stand-in objective with a ``feasible`` method, as FamilyObjective has (minimized)."""

    def feasible(self, params):
        return feasible(params)

    def __call__(self, params, seed):
        assert feasible(params), "a rejected design was evaluated"
        return branin_mi(params)


def test_the_study_loop_uses_the_objectives_feasible_method():
    result = optimize(Membrane(), SPACE, 9, seed=2, direction="minimize", noisy=False, n_init=5)
    assert not any(blocked(t.params) for t in result.trials)
    assert len(result.trials) == 9


def test_a_blocked_family_design_is_zero_without_a_run(tmp_path):
    from porofilm.objective import blocked_design, family_objective
    from porofilm.run_directory import with_overrides
    from porofilm.sim.scaffold_build import scaffold_for

    objective = family_objective("membrane", steps=10, out_root=tmp_path, scenario="quick")
    closed, open_ = {"n_unit": 6, "d_bar": 0.1}, {"n_unit": 4, "d_bar": 0.5}  # throats 0.33 and 2.5 um
    scaffold = scaffold_for(with_overrides(objective.base, family="membrane", n_unit=6, d_bar=0.1))
    assert scaffold.blocks_cell(objective.base.cells.initial_diameter_m)
    assert blocked_design(objective.base, "membrane", closed) and not objective.feasible(closed)
    assert objective.feasible(open_)
    result = objective(closed, 1)
    assert result.value == 0.0 and result.info["blocked"] is True
    assert result.info["throat_diameter_m"] == pytest.approx(20e-6 / 6 * 0.1)
    assert not objective.run_dir(closed, 1).exists() and not any(tmp_path.iterdir())
