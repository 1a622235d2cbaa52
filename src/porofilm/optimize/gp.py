"""Gaussian-process surrogates on BoTorch: building, fitting with restarts, evaluating.

All tensors are float64. ``train_x`` has shape (n, d) in model coordinates (the unit cube
for porofilm's models, raw relaxed coordinates for the seed recipe); ``train_y`` has shape
(n, 1) and is to be maximized.

Two recipes:
- porofilm (default): a learned kernel scale s times a Matern 5/2 kernel with one length
  scale per input (ARD) on the unit cube, the dimension-scaled log-normal length-scale prior
  of Hvarfner et al. (2024), log l ~ N(sqrt(2) + log(d)/2, sqrt(3)) for d inputs, and a gamma
  prior G(2, 1) on s, outputs standardized
  (``learn_outputscale=False`` holds s at 1). A noisy objective (``noisy=True``: simulations
  are stochastic) gets a learned Gaussian noise with the log-normal prior of Hvarfner et al.
  (2024); a deterministic one a tiny fixed noise (``deterministic_noise``), so that the model
  interpolates its data, as it should, instead of explaining structure it has not resolved
  yet as noise.
- seed recipe (``paper=True``): what bayes_opt did in the seed study, an isotropic Matern 5/2
  times a constant, outputs standardized, a fixed noise variance of 1e-6 (scikit-learn's
  ``alpha``), hyperparameters by maximum likelihood without priors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gpytorch
import torch
from botorch.models import SingleTaskGP
from botorch.models.transforms.outcome import Standardize
from gpytorch.constraints import GreaterThan, Interval
from gpytorch.kernels import ScaleKernel
from gpytorch.likelihoods import GaussianLikelihood
from gpytorch.means import ConstantMean
from gpytorch.priors import LogNormalPrior

from porofilm.optimize.covariance import Matern52Kernel
from porofilm.optimize.likelihood import FitProblem, Hyperparameters, fit_map
from porofilm.validation import check_int_range, check_positive

DTYPE = torch.float64


@dataclass(frozen=True)
class GPSettings:
    """How the surrogate is built and fitted.

    paper: use the seed recipe instead of porofilm's (see the module docstring).
    fixed_noise: noise variance on the standardized scale when ``paper`` is set.
    noisy: learn the noise variance (porofilm's recipe); else fix it at ``deterministic_noise``.
    deterministic_noise: noise variance (standardized scale) of a deterministic objective.
    fit_restarts: maximum-likelihood fits from different starting points; the best is kept
        (a single fit beyond ``restart_limit`` observations, where the likelihood is sharp).
    min_noise: lower bound of the learned noise variance (standardized scale).
    learn_outputscale: learn the kernel scale s (porofilm's recipe, with a gamma prior); else s = 1.
    fit_points: beyond this many observations the hyperparameters are fitted on a subset of
        this size (a random draw seeded with the fit's seed); the model then
        conditions on every observation. The likelihood of a few hundred points already
        pins the hyperparameters, and the fit costs O(n^3) per step.
    """

    paper: bool = False
    fixed_noise: float = 1e-6
    noisy: bool = True
    deterministic_noise: float = 1e-6
    fit_restarts: int = 2
    min_noise: float = 1e-6
    restart_limit: int = 100
    fit_points: int = 250
    learn_outputscale: bool = True

    def __post_init__(self) -> None:
        check_positive("GPSettings.fixed_noise", self.fixed_noise)
        check_positive("GPSettings.deterministic_noise", self.deterministic_noise)
        check_int_range("GPSettings.fit_restarts", self.fit_restarts, 1, 100)
        check_positive("GPSettings.min_noise", self.min_noise)
        check_int_range("GPSettings.restart_limit", self.restart_limit, 1, 1 << 30)
        check_int_range("GPSettings.fit_points", self.fit_points, 10, 1 << 30)


def _fixed_noise_likelihood() -> GaussianLikelihood:
    """A Gaussian likelihood whose noise is set, not fitted."""
    likelihood = GaussianLikelihood(noise_constraint=GreaterThan(1e-12))
    likelihood.raw_noise.requires_grad_(False)
    return likelihood


def build_gp(train_x: torch.Tensor, train_y: torch.Tensor, settings: GPSettings) -> SingleTaskGP:
    """An unfitted SingleTaskGP for ``train_x`` (n, d) and ``train_y`` (n, 1)."""
    train_x = train_x.to(DTYPE)
    train_y = train_y.to(DTYPE)
    d = train_x.shape[-1]
    if settings.paper:
        covar = ScaleKernel(
            Matern52Kernel(lengthscale_constraint=Interval(1e-5, 1e5)),
            outputscale_constraint=Interval(1e-5, 1e5),
        )
        likelihood = _fixed_noise_likelihood()
    else:
        # Fitted with the length-scale prior of _lengthscale_priors and the gamma prior on s,
        # started at l = 1 and s = 1; the priors on l and on the noise are those of Hvarfner et
        # al. (2024), "Vanilla Bayesian optimization performs great in high dimensions":
        # log noise ~ N(-4, 1).
        covar = ScaleKernel(
            Matern52Kernel(
                ard_num_dims=d,
                lengthscale_constraint=GreaterThan(_LENGTHSCALE_FLOOR, transform=None, initial_value=1.0),
            ),
            outputscale_constraint=GreaterThan(_OUTPUTSCALE_BOUNDS[0], transform=None, initial_value=1.0),
        )
        if settings.noisy:
            noise_prior = LogNormalPrior(*_NOISE_PRIOR)
            likelihood = GaussianLikelihood(
                noise_prior=noise_prior,
                noise_constraint=GreaterThan(settings.min_noise, transform=None, initial_value=noise_prior.mode),
            )
        else:
            likelihood = _fixed_noise_likelihood()
    model = SingleTaskGP(
        train_x,
        train_y,
        likelihood=likelihood,
        covar_module=covar,
        outcome_transform=Standardize(m=1),
    ).to(DTYPE)
    if settings.paper:
        model.likelihood.noise = torch.tensor(settings.fixed_noise, dtype=DTYPE)
    elif not settings.noisy:
        model.likelihood.noise = torch.tensor(settings.deterministic_noise, dtype=DTYPE)
    return model


def gp_with_hyperparameters(
    train_x: torch.Tensor,
    train_y: torch.Tensor,
    lengthscales: torch.Tensor,
    outputscale: float,
    noise: float,
    mean: float = 0.0,
) -> SingleTaskGP:
    """A Matern 5/2 ARD GP with fixed hyperparameters and no output transform.

    k(x, x') = outputscale * Matern52(|(x - x') / lengthscales|), noise variance ``noise``,
    constant prior mean ``mean``. Used to check the model against closed forms.
    """
    d = train_x.shape[-1]
    model = SingleTaskGP(
        train_x.to(DTYPE),
        train_y.to(DTYPE),
        likelihood=_fixed_noise_likelihood(),
        covar_module=ScaleKernel(Matern52Kernel(ard_num_dims=d)),
        mean_module=ConstantMean(),
        outcome_transform=None,
    ).to(DTYPE)
    # Set after the conversion to float64 so that no value passes through float32.
    model.covar_module.base_kernel.lengthscale = torch.as_tensor(lengthscales, dtype=DTYPE).reshape(1, d)
    model.covar_module.outputscale = torch.tensor(outputscale, dtype=DTYPE)
    model.likelihood.noise = torch.tensor(noise, dtype=DTYPE)
    model.mean_module.constant = torch.tensor(mean, dtype=DTYPE)
    return model.eval()


def log_marginal_likelihood(model: SingleTaskGP) -> float:
    """log p(y | X, hyperparameters) of the model's (transformed) training data, priors excluded."""
    model.eval()
    train_x = model.train_inputs[0]
    train_y = model.train_targets
    with torch.no_grad(), gpytorch.settings.fast_computations(False, False, False):
        prior = model.likelihood(model.forward(train_x))
        return float(prior.log_prob(train_y))


_LENGTHSCALE_FLOOR = 2.5e-2
_NOISE_PRIOR = (-4.0, 1.0)
# Kernel scale s on the standardized scale: a gamma prior G(2, 1), log p(s) = log s - s (the
# shape of Optuna GPSampler's default), mode s = 1 (the variance of standardized data), mean 2.
# The likelihood alone often sends s (together with l) far above 1 on smooth data; the prior
# holds it at a few units and away from 0.
_OUTPUTSCALE_PRIOR = (2.0, 1.0)
_OUTPUTSCALE_BOUNDS = (1e-3, 1e3)


# The length-scale prior: the dimension-scaled log-normal prior of Hvarfner et al. (2024),
# log l ~ N(sqrt(2) + log(d) / 2, sqrt(3)), chosen on the tuning half of bench_bo_suite over
# the symmetric prior -a (l^2 + 1/l^2) with a = 0.3 (docs/optimize.md), which stays as the
# alternative (_DIMENSION_SCALED_PRIOR = False; the benchmarks' variant key
# dimension_scaled_prior). With s fixed at 1, a = 0.1 had beaten the log-normal prior over 20
# seeds x 40 evaluations of bench_bo; with the learned s, a = 0.3 did better than 0.1, 0.2 and
# 0.25 on Branin-MI at 20 evaluations.
_DIMENSION_SCALED_PRIOR = True
_LENGTHSCALE_PENALTY = 0.3


def _lengthscale_priors(d: int) -> tuple[tuple[float, float] | None, float]:
    """The (mu, sigma) log-normal prior and the symmetric penalty a for d length scales."""
    if _DIMENSION_SCALED_PRIOR:
        return (math.sqrt(2.0) + 0.5 * math.log(d), math.sqrt(3.0)), 0.0
    return None, _LENGTHSCALE_PENALTY


def _fit_problem(model: SingleTaskGP, settings: GPSettings) -> FitProblem:
    d = model.train_inputs[0].shape[-1]
    if settings.paper:
        return FitProblem(1, (1e-5, 1e5), True, (1e-5, 1e5), False, (1e-12, 1.0), None, None)
    lengthscale_prior, lengthscale_penalty = _lengthscale_priors(d)
    return FitProblem(
        d, (_LENGTHSCALE_FLOOR, 1e4), settings.learn_outputscale, _OUTPUTSCALE_BOUNDS, settings.noisy,
        (settings.min_noise, 10.0), lengthscale_prior, _NOISE_PRIOR, lengthscale_penalty,
        outputscale_gamma=_OUTPUTSCALE_PRIOR,
    )


def _read(model: SingleTaskGP) -> Hyperparameters:
    return Hyperparameters(
        lengthscales=model.covar_module.base_kernel.lengthscale.detach().reshape(-1).numpy().copy(),
        outputscale=float(model.covar_module.outputscale.detach()),
        mean=float(model.mean_module.constant.detach()),
        noise=float(model.likelihood.noise.detach()),
    )


def _write(model: SingleTaskGP, values: Hyperparameters) -> None:
    kernel = model.covar_module.base_kernel
    kernel.lengthscale = torch.as_tensor(values.lengthscales, dtype=DTYPE).reshape(kernel.lengthscale.shape)
    model.covar_module.outputscale = torch.tensor(values.outputscale, dtype=DTYPE)
    model.mean_module.constant = torch.tensor(values.mean, dtype=DTYPE)
    model.likelihood.noise = torch.tensor(values.noise, dtype=DTYPE)


def _random_start(model: SingleTaskGP, generator: torch.Generator, paper: bool, learn_noise: bool) -> Hyperparameters:
    """A random starting point for the hyperparameters (log-uniform length scales and noise)."""
    start = _read(model)
    log_ls = torch.empty(start.lengthscales.shape, dtype=DTYPE).uniform_(math.log(0.05), math.log(2.0), generator=generator)
    scale = 1.0
    if paper:
        scale = float(model.train_inputs[0].max(0).values.sub(model.train_inputs[0].min(0).values).max().clamp_min(1e-3))
    noise = start.noise
    if learn_noise:
        noise = math.exp(float(torch.empty(1, dtype=DTYPE).uniform_(math.log(1e-3), math.log(0.3), generator=generator)))
    return Hyperparameters((torch.exp(log_ls) * scale).numpy(), start.outputscale, start.mean, noise)


def fit_gp(
    model: SingleTaskGP,
    settings: GPSettings,
    seed: int = 0,
    warm_start: dict[str, torch.Tensor] | None = None,
) -> SingleTaskGP:
    """Fit the hyperparameters by maximum (a posteriori) likelihood; return the model in eval mode.

    The objective is :func:`porofilm.optimize.likelihood.negative_log_posterior` on the
    model's (standardized) training data. The first fit starts from ``warm_start`` (a
    previous model's state dict) when given, else from the defaults; the others from random
    starting points. A fit that fails is skipped; if every fit fails the model keeps its
    starting hyperparameters.
    """
    if warm_start is not None:
        _load_hyperparameters(model, warm_start)
    problem = _fit_problem(model, settings)
    x = model.train_inputs[0].detach()
    y = model.train_targets.detach()
    generator = torch.Generator().manual_seed(int(seed))
    initial = _read(model)
    best, best_loss = None, math.inf
    restarts = settings.fit_restarts if x.shape[-2] <= settings.restart_limit else 1
    for attempt in range(restarts):
        start = initial if attempt == 0 else _random_start(model, generator, settings.paper, problem.learn_noise)
        try:
            fitted, loss = fit_map(x, y, start, problem)
        except (torch.linalg.LinAlgError, RuntimeError, ValueError):  # a failed fit only loses one restart
            continue
        if math.isfinite(loss) and loss < best_loss:
            best, best_loss = fitted, loss
    _write(model, best if best is not None else initial)
    return model.eval()


def hyperparameters(model: SingleTaskGP) -> dict[str, torch.Tensor]:
    """The model's kernel and likelihood parameters (for warm starts), without training data."""
    return {
        k: v.clone()
        for k, v in model.state_dict().items()
        if k.startswith(("covar_module", "likelihood", "mean_module"))
    }


def _load_hyperparameters(model: SingleTaskGP, state: dict[str, torch.Tensor]) -> None:
    own = model.state_dict()
    compatible = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
    model.load_state_dict({**own, **compatible})


def fit_surrogate(
    train_x: torch.Tensor,
    train_y: torch.Tensor,
    settings: GPSettings,
    seed: int = 0,
    warm_start: dict[str, torch.Tensor] | None = None,
) -> SingleTaskGP:
    """Build and fit the surrogate in one call; see :func:`build_gp` and :func:`fit_gp`.

    Beyond ``settings.fit_points`` observations the hyperparameters come from a fit on a
    seeded random subset and the returned model conditions on all observations.
    """
    with gpytorch.settings.cholesky_jitter(float_value=1e-6, double_value=1e-8):
        n = train_x.shape[-2]
        if n <= settings.fit_points:
            return fit_gp(build_gp(train_x, train_y, settings), settings, seed, warm_start)
        generator = torch.Generator().manual_seed(int(seed))
        subset = torch.randperm(n, generator=generator)[: settings.fit_points].sort().values
        fitted = fit_gp(build_gp(train_x[subset], train_y[subset], settings), settings, seed, warm_start)
        model = build_gp(train_x, train_y, settings)
        _load_hyperparameters(model, hyperparameters(fitted))
        return model.eval()
