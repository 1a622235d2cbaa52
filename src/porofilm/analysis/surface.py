"""The GP-reconstructed design space: a Gaussian process fitted to a study's samples.

A BoTorch ``SingleTaskGP`` with a Matern-5/2 kernel (one lengthscale per input, as the seed
study's GP; Zhai & Yeo 2023), inputs scaled to the unit cube with the family's design bounds
and outputs standardized; the noise is learned. The lengthscales carry BoTorch's
dimension-scaled log-normal prior (Hvarfner et al. 2024, "Vanilla Bayesian optimization
performs great in high dimensions"), without which the maximum-likelihood n_unit lengthscale
of the seed trace collapses to zero and every n_unit column is fitted on its own.
The posterior mean is evaluated on every integer n_unit and a fine d_bar grid.

The sampled objectives hold cliffs (e.g. spheres at n_unit 15, d_bar 1.2 close the pores:
N_bio 1860 beside ~30000), and a smooth GP overshoots next to them. The report therefore
gives two incumbents: the best posterior mean at a *sampled* design (robust) and the
best over the whole grid (highest, or lowest for a study that minimizes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from porofilm.analysis.design_space import DesignBounds
from porofilm.validation import check_int_range
from porofilm.torch_threads import torch_threads


@dataclass(frozen=True)
class DesignSurface:
    """A posterior mean on a design grid.

    n_values: shape (n_n,), integer n_unit values.
    d_values: shape (n_d,), d_bar values.
    mean: shape (n_n, n_d), posterior mean of the objective (same unit as the objective).
    std: shape (n_n, n_d), posterior standard deviation of the latent function.
    """

    n_values: np.ndarray
    d_values: np.ndarray
    mean: np.ndarray
    std: np.ndarray

    def best(self, maximize: bool = True) -> tuple[float, float, float]:
        """(best mean, n_unit, d_bar) over the grid: the highest mean, or the lowest when
        ``maximize`` is False."""
        flat = int(np.argmax(self.mean)) if maximize else int(np.argmin(self.mean))
        i, j = np.unravel_index(flat, self.mean.shape)
        return float(self.mean[i, j]), float(self.n_values[i]), float(self.d_values[j])


class FittedSurface:
    """A fitted GP over (n_unit, d_bar) that predicts the posterior mean anywhere."""

    def __init__(self, model, bounds: DesignBounds):
        self._model = model
        self.bounds = bounds

    def predict(self, n_unit: np.ndarray, d_bar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and standard deviation at designs of shape (m,) each."""
        import torch

        x = torch.as_tensor(np.column_stack([np.ravel(n_unit), np.ravel(d_bar)]), dtype=torch.float64)
        with torch.no_grad():
            posterior = self._model.posterior(x)
            mean = posterior.mean.squeeze(-1).numpy()
            std = posterior.variance.clamp_min(0).sqrt().squeeze(-1).numpy()
        return mean, std

    def on_grid(self, d_points: int = 141) -> DesignSurface:
        """Posterior on every integer n_unit in the bounds x ``d_points`` d_bar values."""
        check_int_range("d_points", d_points, 2, 10_000)
        n_values = np.arange(int(np.ceil(self.bounds.n_min)), int(np.floor(self.bounds.n_max)) + 1, dtype=float)
        d_values = np.linspace(self.bounds.d_min, self.bounds.d_max, d_points)
        nn, dd = np.meshgrid(n_values, d_values, indexing="ij")
        mean, std = self.predict(nn, dd)
        return DesignSurface(n_values, d_values, mean.reshape(nn.shape), std.reshape(nn.shape))


def best_sampled_mean(surface: FittedSurface, n_unit: np.ndarray, d_bar: np.ndarray,
                      maximize: bool = True) -> tuple[float, int]:
    """(best posterior mean at the sampled designs, its index into the samples): the
    highest, or the lowest when ``maximize`` is False."""
    mean, _ = surface.predict(n_unit, d_bar)
    index = int(np.argmax(mean)) if maximize else int(np.argmin(mean))
    return float(mean[index]), index


def fit_surface(n_unit: np.ndarray, d_bar: np.ndarray, objective: np.ndarray,
                bounds: DesignBounds, *, seed: int = 0, threads: int = 1) -> FittedSurface:
    """Fit the GP to samples of shape (n,) each; the same seed gives the same fit.

    ``threads``: torch threads during the fit. A study's GP is small (n <= a few thousand)
    and one thread was 3-4x faster than two on a loaded 2-core machine (4.7 s against 17.8 s
    for the 500-sample seed trace)."""
    check_int_range("threads", threads, 1, 1024)
    with torch_threads(threads):
        return _fit(n_unit, d_bar, objective, bounds, seed)


def _fit(n_unit, d_bar, objective, bounds: DesignBounds, seed: int) -> FittedSurface:
    import torch
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from botorch.models.transforms import Normalize, Standardize
    from gpytorch.kernels import MaternKernel
    from gpytorch.mlls import ExactMarginalLogLikelihood
    from gpytorch.priors import LogNormalPrior

    torch.manual_seed(seed)
    x = torch.as_tensor(np.column_stack([n_unit, d_bar]), dtype=torch.float64)
    y = torch.as_tensor(np.asarray(objective, dtype=float).reshape(-1, 1), dtype=torch.float64)
    box = torch.tensor([[bounds.n_min, bounds.d_min], [bounds.n_max, bounds.d_max]], dtype=torch.float64)
    model = SingleTaskGP(
        x,
        y,
        covar_module=MaternKernel(
            nu=2.5,
            ard_num_dims=2,
            lengthscale_prior=LogNormalPrior(math.sqrt(2.0) + math.log(2.0) / 2.0, math.sqrt(3.0)),
        ),
        input_transform=Normalize(d=2, bounds=box),
        outcome_transform=Standardize(m=1),
    )
    fit_gpytorch_mll(ExactMarginalLogLikelihood(model.likelihood, model))
    model.eval()
    return FittedSurface(model, bounds)
