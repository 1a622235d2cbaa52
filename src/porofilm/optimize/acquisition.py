"""Acquisition functions on BoTorch, for maximization.

With posterior mean mu(x), standard deviation s(x) and incumbent f* (both in objective
units, maximization):

- ``ei``: EI(x) = (mu - f* - xi) Phi(z) + s phi(z), z = (mu - f* - xi) / s
  (Mockus 1978; Jones et al. 1998), xi >= 0 trading exploitation for exploration.
- ``logei``: log EI(x), computed stably far into the tail where EI underflows
  (Ament et al. 2023, "Unexpected improvements to expected improvement"); same xi.
- ``ucb``: UCB(x) = mu + kappa s (Srinivas et al. 2010). BoTorch writes it with beta = kappa^2.
- ``lognei``: log noisy EI (Letham et al. 2019; :mod:`porofilm.optimize.noisy_improvement`):
  the improvement of f(x) over the best latent value at the evaluated designs, both uncertain.
  No f* is plugged in (xi is unused): a noisy incumbent's own uncertainty counts, and a design
  already evaluated scores no improvement over itself. Pending points join its conditioning set.

With evaluations still running (pending points X_p, shape (p, d)) the Monte-Carlo forms
qEI, qLogEI and qUCB score x jointly with X_p (Wilson et al. 2018), so a point already
being evaluated gains nothing and parallel workers get different designs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import torch
from botorch.acquisition import (
    AcquisitionFunction,
    ExpectedImprovement,
    LogExpectedImprovement,
    UpperConfidenceBound,
    qExpectedImprovement,
    qLogExpectedImprovement,
    qUpperConfidenceBound,
)
from botorch.exceptions.warnings import NumericsWarning
from botorch.models.model import Model
from botorch.sampling import SobolQMCNormalSampler

from porofilm.optimize.noisy_improvement import LogNoisyExpectedImprovement
from porofilm.validation import check_choice, check_int_range, check_non_negative

ACQUISITION_KINDS = ("logei", "ei", "ucb", "lognei")


@dataclass(frozen=True)
class AcquisitionSettings:
    """kind: logei, ei, ucb or lognei; xi: EI margin in objective units; kappa: UCB multiplier of s.

    mc_samples: quasi-Monte-Carlo samples of the joint posterior when points are pending (and
        always for lognei).
    """

    kind: str = "logei"
    xi: float = 1e-4
    kappa: float = 2.0
    mc_samples: int = 256

    def __post_init__(self) -> None:
        check_choice("acquisition", self.kind, ACQUISITION_KINDS)
        check_non_negative("xi", self.xi)
        check_non_negative("kappa", self.kappa)
        check_int_range("mc_samples", self.mc_samples, 16, 1 << 16)


def make_acquisition(
    model: Model,
    settings: AcquisitionSettings,
    best_f: float,
    pending: torch.Tensor | None = None,
    seed: int = 0,
    baseline: torch.Tensor | None = None,
) -> AcquisitionFunction:
    """The acquisition to maximize over x (shape (b, 1, d) -> (b,)).

    best_f: the incumbent f* in objective units (maximization; unused by lognei).
    pending: designs being evaluated, shape (p, d) in model coordinates, or None.
    baseline: the evaluated designs, shape (n, d) in model coordinates (lognei only).
    """
    if settings.kind == "lognei":
        if baseline is None:
            raise ValueError("lognei needs the evaluated designs as its baseline")
        return LogNoisyExpectedImprovement(model, baseline, pending, samples=settings.mc_samples, seed=seed)
    threshold = torch.tensor(float(best_f) + settings.xi, dtype=torch.float64)
    if pending is None or pending.numel() == 0:
        if settings.kind == "logei":
            return LogExpectedImprovement(model, best_f=threshold)
        if settings.kind == "ei":
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", NumericsWarning)  # plain EI is wanted here
                return ExpectedImprovement(model, best_f=threshold)
        return UpperConfidenceBound(model, beta=settings.kappa**2)
    sampler = SobolQMCNormalSampler(sample_shape=torch.Size([settings.mc_samples]), seed=seed)
    if settings.kind == "logei":
        return qLogExpectedImprovement(model, best_f=threshold, sampler=sampler, X_pending=pending)
    if settings.kind == "ei":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumericsWarning)
            return qExpectedImprovement(model, best_f=threshold, sampler=sampler, X_pending=pending)
    return qUpperConfidenceBound(model, beta=settings.kappa**2, sampler=sampler, X_pending=pending)
