"""Maximum a posteriori fit of a Matern 5/2 GP's hyperparameters, as pure tensor functions.

For inputs X (n, d), targets y (n,), constant mean c, kernel k = s * Matern52(|(x - x') / l|)
and noise variance v, the log marginal likelihood is (Rasmussen & Williams 2006, eq. 2.30)

    log p(y) = -1/2 r^T (K + v I)^-1 r - sum_i log L_ii - n/2 log(2 pi),   r = y - c,

with L the Cholesky factor of K + v I. A log-normal prior LN(mu, sigma) on a positive
hyperparameter h adds log p(h) = -(log h - mu)^2 / (2 sigma^2) - log h, a gamma prior
G(alpha, beta) adds log p(h) = (alpha - 1) log h - beta h (constants dropped).
The symmetric length-scale prior adds log p(l) = -a (l^2 + 1/l^2) per length scale: flat near
l = 1 (the unit cube's width) and steep towards both very short and very long scales, the
shape of the default prior of Optuna's GPSampler (written there on 1/l^2).

The search runs over log l, log s, c and log v with L-BFGS-B (box bounds on the logs), with
exact gradients from autograd. Working on the formulas directly, rather than through the
generic model classes, makes one step cost little more than one Cholesky factorization.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from scipy.optimize import minimize

from porofilm.optimize.covariance import matern52

DTYPE = torch.float64
_JITTERS = (0.0, 1e-8, 1e-6)


@dataclass(frozen=True)
class Hyperparameters:
    """lengthscales (k,) with k = d (ARD) or 1, outputscale s, mean c, noise variance v."""

    lengthscales: np.ndarray
    outputscale: float
    mean: float
    noise: float


@dataclass(frozen=True)
class FitProblem:
    """What is fitted and within which bounds (all positive bounds in natural units).

    lengthscale_prior / noise_prior: (mu, sigma) of log-normal priors, or None (no prior).
    learn_outputscale / learn_noise: whether s and v are free (else held at the start value).
    lengthscale_penalty: a >= 0 of the symmetric length-scale prior (0: none).
    outputscale_gamma / noise_gamma: (alpha, beta) of gamma priors on s and v, or None.
    """

    n_lengthscales: int
    lengthscale_bounds: tuple[float, float]
    learn_outputscale: bool
    outputscale_bounds: tuple[float, float]
    learn_noise: bool
    noise_bounds: tuple[float, float]
    lengthscale_prior: tuple[float, float] | None
    noise_prior: tuple[float, float] | None
    lengthscale_penalty: float = 0.0
    outputscale_gamma: tuple[float, float] | None = None
    noise_gamma: tuple[float, float] | None = None


def _log_normal_log_density(h: torch.Tensor, mu: float, sigma: float) -> torch.Tensor:
    log_h = torch.log(h)
    return (-0.5 * ((log_h - mu) / sigma) ** 2 - log_h).sum()


def _gamma_log_density(h: torch.Tensor, alpha: float, beta: float) -> torch.Tensor:
    return ((alpha - 1.0) * torch.log(h) - beta * h).sum()


def negative_log_posterior(
    x: torch.Tensor, y: torch.Tensor, lengthscales: torch.Tensor, outputscale: torch.Tensor,
    mean: torch.Tensor, noise: torch.Tensor, problem: FitProblem,
) -> torch.Tensor:
    """-(log p(y | X, theta) + log p(theta)), the quantity minimized by :func:`fit_map`."""
    n = x.shape[0]
    covariance = outputscale * matern52(x, x, lengthscales) + noise * torch.eye(n, dtype=x.dtype)
    for jitter in _JITTERS:
        factor, info = torch.linalg.cholesky_ex(covariance + jitter * torch.eye(n, dtype=x.dtype))
        if int(info) == 0:
            break
    else:
        raise torch.linalg.LinAlgError("covariance not positive definite")
    residual = (y - mean).unsqueeze(-1)
    alpha = torch.linalg.solve_triangular(factor, residual, upper=False)
    log_likelihood = -0.5 * alpha.pow(2).sum() - torch.log(torch.diagonal(factor)).sum() - 0.5 * n * math.log(2 * math.pi)
    log_prior = torch.zeros((), dtype=x.dtype)
    if problem.lengthscale_prior is not None:
        log_prior = log_prior + _log_normal_log_density(lengthscales, *problem.lengthscale_prior)
    if problem.lengthscale_penalty > 0.0:
        log_prior = log_prior - problem.lengthscale_penalty * (lengthscales.pow(2) + lengthscales.pow(-2)).sum()
    if problem.outputscale_gamma is not None and problem.learn_outputscale:
        log_prior = log_prior + _gamma_log_density(outputscale, *problem.outputscale_gamma)
    if problem.learn_noise:
        if problem.noise_prior is not None:
            log_prior = log_prior + _log_normal_log_density(noise, *problem.noise_prior)
        if problem.noise_gamma is not None:
            log_prior = log_prior + _gamma_log_density(noise, *problem.noise_gamma)
    return -(log_likelihood + log_prior)


def fit_map(
    x: torch.Tensor, y: torch.Tensor, start: Hyperparameters, problem: FitProblem, maxiter: int = 200
) -> tuple[Hyperparameters, float]:
    """The hyperparameters maximizing the posterior from ``start``, and the minimized loss.

    x: (n, d) inputs; y: (n,) targets. Raises when the loss cannot be evaluated at the start.
    """
    k = problem.n_lengthscales

    def log_bounds(bounds: tuple[float, float]) -> tuple[float, float]:
        return math.log(bounds[0]), math.log(bounds[1])

    z0, box = [], []
    clip = lambda value, bounds: min(max(value, bounds[0]), bounds[1])
    z0 += [math.log(clip(float(v), problem.lengthscale_bounds)) for v in np.broadcast_to(start.lengthscales, (k,))]
    box += [log_bounds(problem.lengthscale_bounds)] * k
    if problem.learn_outputscale:
        z0.append(math.log(clip(start.outputscale, problem.outputscale_bounds)))
        box.append(log_bounds(problem.outputscale_bounds))
    z0.append(float(start.mean))
    box.append((None, None))
    if problem.learn_noise:
        z0.append(math.log(clip(start.noise, problem.noise_bounds)))
        box.append(log_bounds(problem.noise_bounds))

    def unpack(z: torch.Tensor):
        i = k
        lengthscales = torch.exp(z[:k])
        outputscale = torch.tensor(start.outputscale, dtype=DTYPE)
        if problem.learn_outputscale:
            outputscale = torch.exp(z[i])
            i += 1
        mean = z[i]
        i += 1
        noise = torch.exp(z[i]) if problem.learn_noise else torch.tensor(start.noise, dtype=DTYPE)
        return lengthscales, outputscale, mean, noise

    def loss_and_grad(z: np.ndarray) -> tuple[float, np.ndarray]:
        zt = torch.as_tensor(z, dtype=DTYPE).requires_grad_(True)
        try:
            loss = negative_log_posterior(x, y, *unpack(zt), problem)
        except torch.linalg.LinAlgError:
            return math.inf, np.zeros_like(z)
        (grad,) = torch.autograd.grad(loss, zt)
        return float(loss.detach()), grad.numpy().astype(float)

    loss0, _ = loss_and_grad(np.array(z0))
    if not math.isfinite(loss0):
        raise torch.linalg.LinAlgError("covariance not positive definite at the start")
    result = minimize(loss_and_grad, np.array(z0), jac=True, method="L-BFGS-B", bounds=box, options={"maxiter": maxiter})
    z = result.x if math.isfinite(result.fun) and result.fun <= loss0 else np.array(z0)
    with torch.no_grad():
        lengthscales, outputscale, mean, noise = unpack(torch.as_tensor(z, dtype=DTYPE))
    fitted = Hyperparameters(lengthscales.numpy().copy(), float(outputscale), float(mean), float(noise))
    return fitted, float(min(result.fun, loss0)) if math.isfinite(result.fun) else loss0
