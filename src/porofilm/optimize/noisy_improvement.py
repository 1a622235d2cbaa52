"""Log noisy expected improvement, computed by conditioning on posterior draws.

Noisy EI (Letham et al. 2019, "Constrained Bayesian optimization with noisy experiments",
section 4) is the expected improvement of f(x) over the best latent value at the evaluated
designs, both uncertain: the average, over joint posterior draws F_s of f at a conditioning
set C, of the analytic EI of the GP conditioned on f(C) = F_s with incumbent max F_s. C holds
the evaluated designs that may be the best (those that are the largest in some posterior
draw) and the designs still being evaluated. With posterior means mu and covariances Sigma:

  mu_s(x)      = mu(x) + c(x)^T Sigma_C^-1 (F_s - mu_C),   c(x) = Cov[f(x), f(C)]
  sigma_c^2(x) = sigma^2(x) - c(x)^T Sigma_C^-1 c(x)
  log NEI(x)   = log mean_s exp[ log sigma_c(x) + log h((mu_s(x) - max F_s) / sigma_c(x)) ]

with h(z) = phi(z) + z Phi(z), whose logarithm is evaluated stably far into the tail (Ament
et al. 2023). A design in C scores no improvement over itself (sigma_c = 0 there), so a noisy
study does not spend its budget re-evaluating its incumbent. With pending designs in C the
score is the gain of adding x to the designs being evaluated.

Computed from the model's kernel, prior mean and noise in its standardized output units, then
shifted by the log of the output scale so that NEI is in objective units: O(n^2 b) for b
candidates and n observations, as for the analytic EI.
"""

from __future__ import annotations

import math

import torch
from botorch.acquisition import AcquisitionFunction
from botorch.acquisition.analytic import _log_ei_helper
from botorch.acquisition.utils import prune_inferior_points
from botorch.models import SingleTaskGP
from botorch.sampling import SobolQMCNormalSampler
from botorch.utils.transforms import t_batch_mode_transform
from linear_operator.utils.cholesky import psd_safe_cholesky

_PRUNING_DRAWS = 2048
_MIN_VARIANCE = 1e-20
"""Floor of sigma_c^2 (standardized units): reached only at the designs of C themselves."""


class LogNoisyExpectedImprovement(AcquisitionFunction):
    """log NEI(x) of a fitted single-output SingleTaskGP (see the module docstring).

    baseline: the evaluated designs, (n, d) in model coordinates; pending: designs being
    evaluated, (p, d) or None; samples: quasi-Monte-Carlo draws of f(C); seed: their scramble
    (a proposal is a function of the seed and the data).
    """

    def __init__(self, model: SingleTaskGP, baseline: torch.Tensor, pending: torch.Tensor | None = None,
                 samples: int = 256, seed: int = 0) -> None:
        super().__init__(model)
        with torch.no_grad():
            pruning = SobolQMCNormalSampler(sample_shape=torch.Size([_PRUNING_DRAWS]), seed=seed)
            conditioning = prune_inferior_points(model, baseline, sampler=pruning)
            if pending is not None and pending.numel():
                conditioning = torch.cat([conditioning, pending.to(conditioning)])
            conditioning = torch.unique(conditioning, dim=0)
            train_x = model.train_inputs[0]
            noise = model.likelihood.noise.reshape(-1).expand(train_x.shape[0])
            covariance = self._kernel(train_x, train_x) + torch.diag(noise)
            self._chol = psd_safe_cholesky(covariance)
            residual = (model.train_targets - model.mean_module(train_x)).unsqueeze(-1)
            self._alpha = torch.cholesky_solve(residual, self._chol).squeeze(-1)  # (n,)
            cross = self._kernel(train_x, conditioning)  # (n, m)
            self._gain = torch.cholesky_solve(cross, self._chol)  # K^-1 k(X, C), (n, m)
            mean_c = model.mean_module(conditioning) + cross.T @ self._alpha
            sigma_c = self._kernel(conditioning, conditioning) - cross.T @ self._gain
            self._chol_c = psd_safe_cholesky(0.5 * (sigma_c + sigma_c.T))
            engine = torch.quasirandom.SobolEngine(conditioning.shape[0], scramble=True, seed=seed + 1)
            uniform = engine.draw(samples, dtype=train_x.dtype).clamp(1e-10, 1 - 1e-10)
            standard = torch.special.ndtri(uniform)  # (S, m)
            values = mean_c + standard @ self._chol_c.T  # (S, m): joint draws of f(C)
            self._incumbent = values.max(-1).values  # (S,)
            self._weights = torch.cholesky_solve((values - mean_c).T, self._chol_c)  # Sigma_C^-1 (F_s - mu_C), (m, S)
            self._conditioning = conditioning
            self._train_x = train_x
            transform = getattr(model, "outcome_transform", None)
            self._log_scale = float(transform.stdvs.log().sum()) if transform is not None else 0.0

    def _kernel(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return self.model.covar_module(a, b).to_dense()

    @t_batch_mode_transform(expected_q=1)
    def forward(self, X: torch.Tensor) -> torch.Tensor:
        """X (b, 1, d) in model coordinates -> log NEI (b,)."""
        x = X.squeeze(-2)
        to_train = self._kernel(x, self._train_x)  # (b, n)
        mean = self.model.mean_module(x) + to_train @ self._alpha
        prior = self.model.covar_module(x, x, diag=True)
        explained = torch.linalg.solve_triangular(self._chol, to_train.T, upper=False)  # (n, b)
        cross = self._kernel(x, self._conditioning) - to_train @ self._gain  # (b, m)
        explained_c = torch.linalg.solve_triangular(self._chol_c, cross.T, upper=False)  # (m, b)
        variance = (prior - explained.pow(2).sum(0) - explained_c.pow(2).sum(0)).clamp_min(_MIN_VARIANCE)
        std = variance.sqrt()
        conditioned_mean = mean.unsqueeze(-1) + cross @ self._weights  # (b, S)
        z = (conditioned_mean - self._incumbent) / std.unsqueeze(-1)
        log_ei = std.log().unsqueeze(-1) + _log_ei_helper(z)
        return torch.logsumexp(log_ei, dim=-1) - math.log(log_ei.shape[-1]) + self._log_scale
