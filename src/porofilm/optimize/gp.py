"""Gaussian-process surrogates on BoTorch: building, fitting with restarts, evaluating.

All tensors are float64. ``train_x`` has shape (n, d) in model coordinates (the unit cube
for porofilm's models, raw relaxed coordinates for the seed recipe); ``train_y`` has shape
(n, 1) and is to be maximized.

Two recipes:
- porofilm (default): Matern 5/2 kernel with one length scale per input (ARD) and BoTorch's
  dimension-scaled log-normal length-scale prior (Hvarfner et al. 2024), outputs
  standardized, Gaussian noise learned (simulations are stochastic).
- seed recipe (``paper=True``): what bayes_opt did in the seed study, an isotropic Matern 5/2
  times a constant, outputs standardized, a fixed noise variance of 1e-6 (scikit-learn's
  ``alpha``), hyperparameters by maximum likelihood without priors.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import gpytorch
import torch
from botorch.fit import fit_gpytorch_mll
from botorch.models import SingleTaskGP
from botorch.models.transforms.outcome import Standardize
from gpytorch.constraints import GreaterThan, Interval
from gpytorch.kernels import ScaleKernel
from gpytorch.likelihoods import GaussianLikelihood
from gpytorch.means import ConstantMean
from gpytorch.mlls import ExactMarginalLogLikelihood
from gpytorch.priors import LogNormalPrior

from porofilm.optimize.kernels import Matern52Kernel

from porofilm.validation import check_int_range, check_positive

DTYPE = torch.float64


@dataclass(frozen=True)
class GPSettings:
    """How the surrogate is built and fitted.

    paper: use the seed recipe instead of porofilm's (see the module docstring).
    fixed_noise: noise variance on the standardized scale when ``paper`` is set.
    fit_restarts: maximum-likelihood fits from different starting points; the best is kept
        (a single fit beyond ``restart_limit`` observations, where the likelihood is sharp).
    min_noise: lower bound of the learned noise variance (standardized scale).
    """

    paper: bool = False
    fixed_noise: float = 1e-6
    fit_restarts: int = 2
    min_noise: float = 1e-6
    restart_limit: int = 100

    def __post_init__(self) -> None:
        check_positive("GPSettings.fixed_noise", self.fixed_noise)
        check_int_range("GPSettings.fit_restarts", self.fit_restarts, 1, 100)
        check_positive("GPSettings.min_noise", self.min_noise)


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
        likelihood = GaussianLikelihood(noise_constraint=GreaterThan(1e-12))
        likelihood.raw_noise.requires_grad_(False)
    else:
        # Priors of Hvarfner et al. (2024), "Vanilla Bayesian optimization performs great in
        # high dimensions": log l ~ N(sqrt(2) + log(d)/2, 3), log noise ~ N(-4, 1).
        lengthscale_prior = LogNormalPrior(loc=math.sqrt(2) + 0.5 * math.log(d), scale=math.sqrt(3))
        covar = Matern52Kernel(
            ard_num_dims=d,
            lengthscale_prior=lengthscale_prior,
            lengthscale_constraint=GreaterThan(2.5e-2, transform=None, initial_value=lengthscale_prior.mode),
        )
        noise_prior = LogNormalPrior(loc=-4.0, scale=1.0)
        likelihood = GaussianLikelihood(
            noise_prior=noise_prior,
            noise_constraint=GreaterThan(settings.min_noise, transform=None, initial_value=noise_prior.mode),
        )
    model = SingleTaskGP(
        train_x,
        train_y,
        likelihood=likelihood,
        covar_module=covar,
        outcome_transform=Standardize(m=1),
    ).to(DTYPE)
    if settings.paper:
        model.likelihood.noise = torch.tensor(settings.fixed_noise, dtype=DTYPE)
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
        likelihood=GaussianLikelihood(noise_constraint=GreaterThan(1e-12)),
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


def _loss(mll: ExactMarginalLogLikelihood) -> float:
    model = mll.model
    model.train()
    with torch.no_grad():
        output = model(*model.train_inputs)
        value = float(mll(output, model.train_targets))
    return -value


def _randomize(model: SingleTaskGP, generator: torch.Generator, paper: bool) -> None:
    """A random starting point for the hyperparameters (log-uniform length scales)."""
    kernel = model.covar_module.base_kernel if paper else model.covar_module
    shape = kernel.lengthscale.shape
    log_ls = torch.empty(shape, dtype=DTYPE).uniform_(math.log(0.05), math.log(2.0), generator=generator)
    scale = 1.0
    if paper:
        scale = float(model.train_inputs[0].max(0).values.sub(model.train_inputs[0].min(0).values).max().clamp_min(1e-3))
    kernel.lengthscale = torch.exp(log_ls) * scale
    if not paper:
        noise = math.exp(float(torch.empty(1, dtype=DTYPE).uniform_(math.log(1e-3), math.log(0.3), generator=generator)))
        model.likelihood.noise = noise


def fit_gp(
    model: SingleTaskGP,
    settings: GPSettings,
    seed: int = 0,
    warm_start: dict[str, torch.Tensor] | None = None,
) -> SingleTaskGP:
    """Fit the hyperparameters by maximum (a posteriori) likelihood; return the model in eval mode.

    The first fit starts from ``warm_start`` (a previous model's state dict) when given, else
    from the defaults; the others from random starting points. A fit that fails is skipped;
    if every fit fails the model keeps its starting hyperparameters.
    """
    mll = ExactMarginalLogLikelihood(model.likelihood, model)
    generator = torch.Generator().manual_seed(int(seed))
    initial = {k: v.clone() for k, v in model.state_dict().items()}
    best_state, best_loss = None, math.inf
    n = model.train_inputs[0].shape[-2]
    restarts = settings.fit_restarts if n <= settings.restart_limit else 1
    for attempt in range(restarts):
        model.load_state_dict(initial)
        if attempt == 0 and warm_start is not None:
            _load_hyperparameters(model, warm_start)
        elif attempt > 0:
            _randomize(model, generator, settings.paper)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fit_gpytorch_mll(mll, optimizer_kwargs={"options": {"maxiter": 200}})
            loss = _loss(mll)
        except Exception:  # a failed fit (e.g. not positive definite) only loses one restart
            continue
        if math.isfinite(loss) and loss < best_loss:
            best_loss = loss
            best_state = {k: v.clone() for k, v in model.state_dict().items()}
    model.load_state_dict(best_state if best_state is not None else initial)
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
    """Build and fit the surrogate in one call; see :func:`build_gp` and :func:`fit_gp`."""
    with gpytorch.settings.cholesky_jitter(float_value=1e-6, double_value=1e-8):
        return fit_gp(build_gp(train_x, train_y, settings), settings, seed, warm_start)
