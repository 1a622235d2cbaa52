import math

import numpy as np
import pytest
import torch
from botorch.utils.testing import MockModel, MockPosterior
from scipy.stats import norm

from porofilm.optimize.acquisition import AcquisitionSettings, make_acquisition
from porofilm.optimize.maximize import maximize_mixed
from porofilm.optimize.sampler import SamplerSettings, make_sampler
from porofilm.optimize.space import DesignSpace, FloatParam, IntParam

DT = torch.float64


def _mock(mean: float, std: float) -> MockModel:
    return MockModel(MockPosterior(mean=torch.tensor([[mean]], dtype=DT), variance=torch.tensor([[std**2]], dtype=DT)))


@pytest.mark.parametrize("mean,std,best", [(1.0, 0.5, 0.7), (0.2, 2.0, 1.5), (-3.0, 0.3, 0.0)])
def test_ei_logei_and_ucb_match_their_closed_forms(mean, std, best):
    xi, kappa = 0.05, 2.0
    x = torch.zeros(1, 1, 1, dtype=DT)
    settings = dict(xi=xi, kappa=kappa)
    ei = make_acquisition(_mock(mean, std), AcquisitionSettings("ei", **settings), best)(x).item()
    logei = make_acquisition(_mock(mean, std), AcquisitionSettings("logei", **settings), best)(x).item()
    ucb = make_acquisition(_mock(mean, std), AcquisitionSettings("ucb", **settings), best)(x).item()
    z = (mean - best - xi) / std
    expected_ei = (mean - best - xi) * norm.cdf(z) + std * norm.pdf(z)
    assert ei == pytest.approx(expected_ei, rel=1e-10)
    assert logei == pytest.approx(math.log(expected_ei), rel=1e-8)
    assert ucb == pytest.approx(mean + kappa * std, rel=1e-12)


def _bumpy(x: torch.Tensor) -> torch.Tensor:
    """A mixed-space test acquisition on (n, y): global maximum at n = 7, y = 0.3."""
    n, y = x[..., 0, 0] * 14 + 1, x[..., 0, 1]
    main = torch.exp(-((n - 7.2) ** 2) / 2) * torch.exp(-((y - 0.3) ** 2) / 0.02)
    decoy = 0.9 * torch.exp(-((n - 13) ** 2) / 0.5) * torch.exp(-((y - 0.85) ** 2) / 0.001)
    return main + decoy + 0.05 * torch.sin(20 * y)


def test_integer_enumeration_finds_the_true_maximum_of_a_mixed_space():
    space = DesignSpace((IntParam("n", 1, 15), FloatParam("y", 0.0, 1.0)))
    grid = torch.as_tensor(space.integer_grid_unit(), dtype=DT)
    bounds = torch.tensor([[0.0, 0.0], [1.0, 1.0]], dtype=DT)
    x, value = maximize_mixed(_bumpy, bounds, space.integer_columns, grid, raw_samples=16, n_restarts=2, seed=3)
    # Brute force: every integer value on a 1e-5 grid of y.
    y = torch.linspace(0, 1, 100_001, dtype=DT)
    best = -math.inf
    for u in grid[:, 0]:
        xs = torch.stack([u.expand_as(y), y], -1).unsqueeze(-2)
        best = max(best, _bumpy(xs).max().item())
    assert space.from_unit(x.numpy())["n"] == 7
    assert float(x[0] * 14 + 1) == 7.0  # the integer coordinate sits exactly on its grid
    assert value == pytest.approx(best, abs=1e-9)
    assert value >= best - 1e-12


def test_pending_points_give_parallel_workers_different_designs():
    space = DesignSpace((IntParam("n", 1, 15), FloatParam("y", 0.0, 1.0)))
    rng = np.random.default_rng(0)
    units = rng.random((12, 2))
    units[:, 0] = np.round(units[:, 0] * 14) / 14
    values = -((units[:, 0] - 0.5) ** 2) - (units[:, 1] - 0.4) ** 2
    for acquisition in ("logei", "ei", "ucb", "lognei", "paper-ei"):
        sampler = make_sampler(space, SamplerSettings(acquisition=acquisition, n_init=4), seed=0)
        first = sampler.propose(12, units, values)
        second = sampler.propose(13, units, values, pending_units=first.unit[None, :])
        third = sampler.propose(14, units, values, pending_units=np.stack([first.unit, second.unit]))
        designs = {tuple(p.design.values()) for p in (first, second, third)}
        assert len(designs) == 3, acquisition
        assert first.phase == "bo"


def test_noisy_ei_never_scores_an_evaluated_design_above_a_new_one():
    """On a grid of 15 x 9 designs with noisy values, lognei gives every evaluated design a
    lower score than its proposal, which is a design not yet evaluated."""
    space = DesignSpace((IntParam("n", 1, 15), IntParam("k", 0, 8)))
    rng = np.random.default_rng(2)
    grid = np.array([(n, k) for n in range(15) for k in range(9)], dtype=float) / (14.0, 8.0)
    units = grid[rng.choice(len(grid), 25, replace=False)]
    values = np.exp(-8 * ((units[:, 0] - 0.6) ** 2 + (units[:, 1] - 0.7) ** 2)) + rng.normal(0, 0.3, len(units))
    sampler = make_sampler(space, SamplerSettings(acquisition="lognei", n_init=4, noisy=True), seed=0)
    proposal = sampler.propose(25, units, values)
    evaluated = {tuple(space.from_unit(u).values()) for u in units}
    assert tuple(proposal.design.values()) not in evaluated
    model = sampler.fit(units, values, 25)
    train_x = torch.as_tensor(units, dtype=DT)
    acquisition = make_acquisition(model, AcquisitionSettings("lognei"), 0.0, baseline=train_x)
    with torch.no_grad():
        at_evaluated = acquisition(train_x.unsqueeze(-2))
        at_proposal = acquisition(torch.as_tensor(proposal.unit, dtype=DT).reshape(1, 1, -1))
    assert float(at_evaluated.max()) < float(at_proposal)


def test_paper_recipe_floors_a_continuous_integer():
    space = DesignSpace((IntParam("n_unit", 1, 15), FloatParam("d_bar", 0.1, 0.9)))
    sampler = make_sampler(space, SamplerSettings(acquisition="paper-ei", n_init=2), seed=1)
    rng = np.random.default_rng(1)
    units = rng.random((8, 2))
    values = np.sin(6 * units[:, 0]) + units[:, 1]
    proposal = sampler.propose(8, units, values)
    relaxed = sampler.relaxed_values(proposal)["n_unit"]
    assert 1.0 <= relaxed < 16.0
    assert proposal.design["n_unit"] == math.floor(relaxed)


def test_search_around_incumbents_finds_a_narrow_peak_the_raw_samples_miss():
    """A spike of width 2e-3 next to an incumbent: 16 raw points cannot see it, the incumbent's neighbourhood does."""
    peak = torch.tensor([0.613, 0.287], dtype=DT)

    def spike(x: torch.Tensor) -> torch.Tensor:
        return torch.exp(-((x[..., 0, :] - peak) ** 2).sum(-1) / (2 * 2e-3**2)) + 1e-3 * x[..., 0, 0]

    bounds = torch.tensor([[0.0, 0.0], [1.0, 1.0]], dtype=DT)
    empty = torch.zeros(1, 0, dtype=DT)
    blind, blind_value = maximize_mixed(spike, bounds, (), empty, raw_samples=16, n_restarts=2, seed=0)
    incumbent = (peak + torch.tensor([0.006, -0.004], dtype=DT)).unsqueeze(0)
    x, value = maximize_mixed(spike, bounds, (), empty, raw_samples=16, n_restarts=2, seed=0, incumbents=incumbent)
    assert blind_value < 0.5  # the check is not vacuous
    assert value == pytest.approx(1.0 + 1e-3 * float(peak[0]), abs=1e-6)
    torch.testing.assert_close(x, peak, atol=1e-5, rtol=0)


def test_noisy_ei_agrees_with_botorchs_monte_carlo_form():
    """Conditioning on draws at the incumbents (porofilm) and drawing candidate and incumbents
    jointly (BoTorch's qLogNoisyExpectedImprovement) estimate the same NEI in objective units."""
    from botorch.acquisition import qLogNoisyExpectedImprovement
    from botorch.sampling import SobolQMCNormalSampler

    space = DesignSpace((IntParam("n", 1, 15), FloatParam("y", 0.0, 1.0)))
    rng = np.random.default_rng(4)
    units = rng.random((30, 2))
    units[:, 0] = np.round(units[:, 0] * 14) / 14
    values = 300 - 200 * (units[:, 0] - 0.6) ** 2 + 50 * units[:, 1] + rng.normal(0, 20, 30)
    model = make_sampler(space, SamplerSettings(n_init=4), seed=0).fit(units, values, 30)
    train_x = torch.as_tensor(units, dtype=DT)
    ours = make_acquisition(model, AcquisitionSettings("lognei", mc_samples=16384), 0.0, baseline=train_x, seed=1)
    theirs = qLogNoisyExpectedImprovement(model, X_baseline=train_x, prune_baseline=False, tau_max=1e-4,
                                          tau_relu=1e-8, sampler=SobolQMCNormalSampler(torch.Size([65536]), seed=1))
    candidates = torch.as_tensor(rng.random((40, 1, 2)), dtype=DT)
    with torch.no_grad():
        a, b = ours(candidates), theirs(candidates)
    away_from_the_tail = b > b.max() - 3.0  # further out both are rare-event estimates
    assert int(away_from_the_tail.sum()) >= 5
    assert torch.allclose(a[away_from_the_tail], b[away_from_the_tail], atol=0.12)
