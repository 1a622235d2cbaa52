import dataclasses
import math

import numpy as np
import pytest
import torch
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from porofilm.optimize import gp as gp_module
from porofilm.optimize.gp import (
    DTYPE,
    GPSettings,
    _fit_problem,
    _read,
    fit_surrogate,
    gp_with_hyperparameters,
    log_marginal_likelihood,
)
from porofilm.optimize.likelihood import FitProblem, fit_map, negative_log_posterior


@pytest.fixture
def data():
    g = torch.Generator().manual_seed(4)
    x = torch.rand(25, 3, generator=g, dtype=DTYPE)
    y = torch.sin(5 * x[:, :1]) + x[:, 1:2] ** 2 - x[:, 2:3]
    x_test = torch.cat([torch.rand(30, 3, generator=g, dtype=DTYPE), x[:3] + 1e-5])
    return x, y, x_test


@pytest.mark.parametrize("noise", [1e-6, 1e-2])
def test_gp_matches_scikit_learn_with_fixed_hyperparameters(data, noise):
    x, y, x_test = data
    lengthscales, outputscale, mean = [0.3, 0.8, 1.7], 1.9, 0.25
    model = gp_with_hyperparameters(x, y, torch.tensor(lengthscales, dtype=DTYPE), outputscale, noise, mean)
    with torch.no_grad():
        posterior = model.posterior(x_test)
        mu = posterior.mean.reshape(-1).numpy()
        sd = posterior.variance.sqrt().reshape(-1).numpy()
    kernel = ConstantKernel(outputscale, "fixed") * Matern(lengthscales, "fixed", nu=2.5)
    reference = GaussianProcessRegressor(kernel, alpha=noise, optimizer=None).fit(x.numpy(), y.numpy().ravel() - mean)
    mu_ref, sd_ref = reference.predict(x_test.numpy(), return_std=True)
    np.testing.assert_allclose(mu, mu_ref + mean, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sd, sd_ref, rtol=0, atol=1e-8)
    # The constant mean shifts the data, which leaves the likelihood of the residuals unchanged.
    assert log_marginal_likelihood(model) == pytest.approx(reference.log_marginal_likelihood_value_, rel=1e-10)


def test_fitted_gp_learns_the_noise_level():
    g = torch.Generator().manual_seed(0)
    x = torch.rand(150, 2, generator=g, dtype=DTYPE)
    sigma = 0.1
    y = torch.sin(6 * x[:, :1]) * torch.cos(3 * x[:, 1:]) + sigma * torch.randn(150, 1, generator=g, dtype=DTYPE)
    model = fit_surrogate(x, y, GPSettings(), seed=0)
    noise_std = math.sqrt(model.likelihood.noise.item()) * model.outcome_transform.stdvs.item()
    assert 0.7 * sigma < noise_std < 1.3 * sigma
    with torch.no_grad():
        x_test = torch.rand(200, 2, generator=g, dtype=DTYPE)
        error = model.posterior(x_test).mean - torch.sin(6 * x_test[:, :1]) * torch.cos(3 * x_test[:, 1:])
    assert float(error.pow(2).mean().sqrt()) < 0.5 * sigma


def test_paper_recipe_has_one_length_scale_and_fixed_noise():
    g = torch.Generator().manual_seed(1)
    x = torch.rand(30, 2, generator=g, dtype=DTYPE) * torch.tensor([15.0, 0.8], dtype=DTYPE)
    y = torch.sin(x[:, :1]) + 0.01 * torch.randn(30, 1, generator=g, dtype=DTYPE)
    model = fit_surrogate(x, y, GPSettings(paper=True))
    assert model.covar_module.base_kernel.lengthscale.numel() == 1
    assert model.likelihood.noise.item() == pytest.approx(1e-6, rel=1e-6)


def test_fitted_objective_is_the_exact_marginal_likelihood_plus_log_normal_priors(data):
    """The MAP objective pins the GP mathematics: its likelihood part equals scikit-learn's."""
    x, y, _ = data
    lengthscales, outputscale, noise, mean = torch.tensor([0.3, 0.8, 1.7], dtype=DTYPE), 1.9, 1e-2, 0.25
    model = gp_with_hyperparameters(x, y, lengthscales, outputscale, noise, mean)
    no_prior = FitProblem(3, (1e-3, 1e3), True, (1e-3, 1e3), True, (1e-6, 1.0), None, None)
    args = (x, y.reshape(-1), lengthscales, torch.tensor(outputscale, dtype=DTYPE), torch.tensor(mean, dtype=DTYPE),
            torch.tensor(noise, dtype=DTYPE))
    loss = negative_log_posterior(*args, no_prior).item()
    assert -loss == pytest.approx(log_marginal_likelihood(model), rel=1e-12)
    mu, sigma = 0.4, 1.3
    with_prior = FitProblem(3, (1e-3, 1e3), True, (1e-3, 1e3), True, (1e-6, 1.0), (mu, sigma), (mu, sigma))
    log_l = torch.log(lengthscales)
    log_prior = (-0.5 * ((log_l - mu) / sigma) ** 2 - log_l).sum() - 0.5 * ((math.log(noise) - mu) / sigma) ** 2 - math.log(noise)
    assert negative_log_posterior(*args, with_prior).item() == pytest.approx(loss - log_prior.item(), rel=1e-12)
    symmetric = FitProblem(3, (1e-3, 1e3), True, (1e-3, 1e3), True, (1e-6, 1.0), None, None, 0.1)
    penalty = 0.1 * (lengthscales**2 + lengthscales**-2).sum().item()
    assert negative_log_posterior(*args, symmetric).item() == pytest.approx(loss + penalty, rel=1e-12)
    gamma = FitProblem(3, (1e-3, 1e3), True, (1e-3, 1e3), True, (1e-6, 1.0), None, None,
                       outputscale_gamma=(2.0, 1.0), noise_gamma=(1.1, 30.0))
    log_gamma = (math.log(outputscale) - outputscale) + (0.1 * math.log(noise) - 30.0 * noise)
    assert negative_log_posterior(*args, gamma).item() == pytest.approx(loss - log_gamma, rel=1e-12)


def _two_input_fit():
    """Length scales (2,) of the default surrogate on y = sin(6 x_0), 25 points: x_1 irrelevant."""
    g = torch.Generator().manual_seed(3)
    x = torch.rand(25, 2, generator=g, dtype=DTYPE)
    y = torch.sin(6.0 * x[:, :1])
    model = fit_surrogate(x, y, GPSettings(noisy=False))
    return model.covar_module.base_kernel.lengthscale.detach().reshape(-1)


def test_the_dimension_scaled_prior_lets_an_irrelevant_input_run_long():
    """The default log-normal prior is nearly flat towards long scales: an input that y does
    not depend on gets a length scale far beyond the cube's width (and still inside the
    upper bound of 1e4), the relevant one a scale of the wave's."""
    lengthscales = _two_input_fit()
    assert 0.2 < lengthscales[0] < 1.0
    assert 50.0 < lengthscales[1] < 5e3
    assert lengthscales[1] > 50.0 * lengthscales[0]


def test_the_symmetric_length_scale_prior_keeps_an_irrelevant_input_long_but_finite(monkeypatch):
    """The alternative prior -a (l^2 + 1/l^2) holds the irrelevant input's scale at a few
    units by its l^2 term (without it the fit runs to the upper bound of 1e4)."""
    monkeypatch.setattr(gp_module, "_DIMENSION_SCALED_PRIOR", False)
    lengthscales = _two_input_fit()
    assert lengthscales[0] < 0.6
    assert 3.0 < lengthscales[1] < 20.0
    assert lengthscales[1] > 5.0 * lengthscales[0]


def test_the_kernel_scale_is_learned_and_its_gamma_prior_holds_it_near_the_data_variance():
    """On standardized data that a unit-variance process explains poorly (a smooth wave, a
    straight line), the likelihood alone sends the kernel scale s far above 1; the prior
    G(2, 1) keeps the fitted s above 1 but well below that maximum-likelihood value."""
    g = torch.Generator().manual_seed(6)
    x = torch.rand(30, 1, generator=g, dtype=DTYPE)
    for y in (torch.sin(4 * math.pi * x), x.clone()):
        model = fit_surrogate(x, y, GPSettings(noisy=False))
        problem = _fit_problem(model, GPSettings(noisy=False))
        assert problem.learn_outputscale and problem.outputscale_gamma is not None
        data = (model.train_inputs[0], model.train_targets)
        start = _read(model)
        posterior, _ = fit_map(*data, start, problem)
        likelihood, _ = fit_map(*data, start, dataclasses.replace(problem, outputscale_gamma=None))
        fitted = model.covar_module.outputscale.item()
        assert fitted == pytest.approx(posterior.outputscale, rel=1e-3)
        assert 1.5 < fitted < 10.0
        assert likelihood.outputscale > 2.0 * fitted


def test_fit_reaches_a_stationary_point_of_the_posterior():
    g = torch.Generator().manual_seed(2)
    x = torch.rand(40, 2, generator=g, dtype=DTYPE)
    y = torch.sin(4 * x[:, :1]) + 0.05 * torch.randn(40, 1, generator=g, dtype=DTYPE)
    model = fit_surrogate(x, y, GPSettings(), seed=0)
    ls = model.covar_module.base_kernel.lengthscale.detach().reshape(-1).clone().requires_grad_(True)
    noise = model.likelihood.noise.detach().reshape(()).clone().requires_grad_(True)
    mean = model.mean_module.constant.detach().reshape(()).clone().requires_grad_(True)
    scale = model.covar_module.outputscale.detach().reshape(()).clone().requires_grad_(True)
    problem = _fit_problem(model, GPSettings())
    loss = negative_log_posterior(model.train_inputs[0], model.train_targets, ls, scale, mean, noise, problem)
    grads = torch.autograd.grad(loss, (ls, noise, mean, scale))
    # Gradients with respect to the log-parameters (and the mean) vanish at an interior optimum.
    assert float((grads[0] * ls).abs().max()) < 1e-3
    assert abs(float(grads[1] * noise)) < 1e-3
    assert abs(float(grads[2])) < 1e-3
    assert abs(float(grads[3] * scale)) < 1e-3


def test_deterministic_objective_gets_a_tiny_fixed_noise_and_interpolates():
    g = torch.Generator().manual_seed(3)
    x = torch.rand(30, 2, generator=g, dtype=DTYPE)
    y = torch.sin(5 * x[:, :1]) * torch.cos(2 * x[:, 1:])
    model = fit_surrogate(x, y, GPSettings(noisy=False, deterministic_noise=1e-6), seed=0)
    assert model.likelihood.noise.item() == pytest.approx(1e-6, rel=1e-9)
    with torch.no_grad():
        posterior = model.posterior(x)
    spread = float(y.std())
    assert float((posterior.mean - y).abs().max()) < 1e-3 * spread
    assert float(posterior.variance.sqrt().max()) < 1e-2 * spread


def test_large_data_fit_on_a_subset_conditions_on_every_point():
    g = torch.Generator().manual_seed(5)
    x = torch.rand(120, 2, generator=g, dtype=DTYPE)
    y = torch.sin(6 * x[:, :1]) + 0.1 * torch.randn(120, 1, generator=g, dtype=DTYPE)
    settings = GPSettings(fit_points=40)
    model = fit_surrogate(x, y, settings, seed=7)
    again = fit_surrogate(x, y, settings, seed=7)
    full = fit_surrogate(x, y, GPSettings(), seed=7)
    assert model.train_inputs[0].shape[-2] == 120
    assert torch.equal(model.covar_module.base_kernel.lengthscale, again.covar_module.base_kernel.lengthscale)
    # Forty points already pin the length scale to within a factor of two of the full fit.
    ratio = model.covar_module.base_kernel.lengthscale / full.covar_module.base_kernel.lengthscale
    assert float(ratio.max()) < 2.0 and float(ratio.min()) > 0.5
