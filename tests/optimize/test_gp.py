import math

import numpy as np
import pytest
import torch
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from porofilm.optimize.gp import DTYPE, GPSettings, fit_surrogate, gp_with_hyperparameters, log_marginal_likelihood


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
