"""Choosing the next design: a scrambled Sobol start, then GP-based Bayesian optimization.

Coordinates. Every evaluated design is kept as a point u of the unit cube:
- porofilm's acquisitions (``logei``, ``ei``, ``ucb``) put an integer parameter on the grid
  u = (k - low) / (high - low) and enumerate its values exactly when maximizing;
- the seed recipe (``paper-ei``, ``paper-ucb``) relaxes it as bayes_opt did in the seed study:
  a continuous value v in [low, high + 1) is proposed and the design uses floor(v); the GP
  sees v. The seed recipe also models raw coordinates (u times each parameter's span) with a
  single length scale and a fixed noise of 1e-6, and takes the best observed value as f*.

The initial design is point ``number`` of a scrambled Sobol sequence seeded with the study
seed (the same points in both recipes). BO begins once ``n_init`` trials exist and at least
two have values; until then the Sobol sequence continues.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import torch
from scipy.stats import qmc
from threadpoolctl import threadpool_limits

from porofilm.optimize.acquisition import AcquisitionSettings, make_acquisition
from porofilm.optimize.gp import DTYPE, GPSettings, fit_surrogate
from porofilm.optimize.maximize import maximize_mixed
from porofilm.optimize.space import DesignSpace, IntParam
from porofilm.validation import check_choice, check_int_range, check_non_negative

ACQUISITIONS = ("logei", "ei", "ucb", "paper-ei", "paper-ucb")


@dataclass(frozen=True)
class SamplerSettings:
    """How designs are chosen.

    acquisition: logei (default), ei, ucb, paper-ei or paper-ucb (the seed recipe).
    n_init: size of the scrambled Sobol initial design.
    xi: EI margin in objective units; kappa: UCB multiplier of the posterior std.
    raw_samples: quasi-random continuous points scored in all, spread over the integer
        combinations (at least 16 each).
    n_restarts: gradient searches started from the best raw points (besides one per
        combination and one per incumbent).
    n_incumbents: the best evaluated designs whose neighbourhoods are searched as well.
    fit_restarts: GP maximum-likelihood fits from different starts.
    noisy: the objective is stochastic: the GP learns its noise, and f* (and the reported
        best) is the best posterior mean among evaluated points. Otherwise the GP has a tiny
        fixed noise and f* is the best observed value.
    """

    acquisition: str = "logei"
    n_init: int = 10
    xi: float = 1e-4
    kappa: float = 2.0
    raw_samples: int = 2048
    n_restarts: int = 10
    n_incumbents: int = 3
    fit_restarts: int = 2
    noisy: bool = True

    def __post_init__(self) -> None:
        check_choice("acquisition", self.acquisition, ACQUISITIONS)
        check_int_range("n_init", self.n_init, 1, 100_000)
        check_non_negative("xi", self.xi)
        check_non_negative("kappa", self.kappa)
        check_int_range("raw_samples", self.raw_samples, 1, 1 << 20)
        check_int_range("n_restarts", self.n_restarts, 1, 10_000)
        check_int_range("n_incumbents", self.n_incumbents, 0, 1000)
        check_int_range("fit_restarts", self.fit_restarts, 1, 100)

    @property
    def paper(self) -> bool:
        return self.acquisition.startswith("paper-")

    @property
    def kind(self) -> str:
        return self.acquisition.removeprefix("paper-")


@dataclass(frozen=True)
class Proposal:
    """A design to evaluate, its unit-cube point (relaxed in the seed recipe) and its phase."""

    design: dict[str, int | float]
    unit: np.ndarray
    phase: str


class BayesianSampler:
    """Proposes designs for a space; stateless between calls, so any history gives one answer."""

    def __init__(self, space: DesignSpace, settings: SamplerSettings, seed: int = 0):
        self.space = space
        self.settings = settings
        self.seed = int(seed)
        self.gp_settings = GPSettings(paper=settings.paper, noisy=settings.noisy, fit_restarts=settings.fit_restarts)
        self.acq_settings = AcquisitionSettings(kind=settings.kind, xi=settings.xi, kappa=settings.kappa)
        if settings.paper:
            self._scale = torch.tensor(
                [p.high - p.low + (1 if isinstance(p, IntParam) else 0) for p in space.params], dtype=DTYPE
            )
            self._integer_columns: tuple[int, ...] = ()
            self._integer_grid = torch.zeros(1, 0, dtype=DTYPE)
        else:
            self._scale = torch.ones(space.dim, dtype=DTYPE)
            self._integer_columns = space.integer_columns
            self._integer_grid = torch.as_tensor(space.integer_grid_unit(), dtype=DTYPE)

    # -- coordinates -------------------------------------------------------------------
    def unit_of(self, design: dict[str, int | float], relaxed: dict[str, float] | None = None) -> np.ndarray:
        """The unit-cube point of an evaluated design (the relaxed values in the seed recipe)."""
        if self.settings.paper:
            u = []
            for p in self.space.params:
                if isinstance(p, IntParam):
                    value = relaxed[p.name] if relaxed and p.name in relaxed else design[p.name] + 0.5
                    u.append((value - p.low) / (p.high - p.low + 1))
                else:
                    u.append(p.to_unit(design[p.name]))
            return np.array(u, dtype=float)
        return self.space.to_unit(design)

    def relaxed_values(self, proposal: Proposal) -> dict[str, float]:
        """The continuous values of the integer parameters in the seed recipe (else empty)."""
        if not self.settings.paper:
            return {}
        return {
            p.name: float(p.low + proposal.unit[i] * (p.high - p.low + 1))
            for i, p in enumerate(self.space.params)
            if isinstance(p, IntParam)
        }

    def _design_from_unit(self, u: np.ndarray) -> dict[str, int | float]:
        if self.settings.paper:
            return self.space.from_uniform(np.clip(u, 0.0, 1.0 - 1e-12))
        return self.space.from_unit(u)

    # -- proposals ---------------------------------------------------------------------
    def sobol_point(self, index: int) -> Proposal:
        """Point ``index`` of the scrambled Sobol sequence seeded with the study seed."""
        count = 1 << max(0, math.ceil(math.log2(index + 1)))
        u = qmc.Sobol(self.space.dim, scramble=True, seed=self.seed).random(count)[index]
        design = self.space.from_uniform(u)
        unit = u.copy() if self.settings.paper else self.space.to_unit(design)
        if self.settings.paper:
            for i, p in enumerate(self.space.params):
                if not isinstance(p, IntParam):
                    unit[i] = p.to_unit(design[p.name])
        return Proposal(design=design, unit=unit, phase="sobol")

    def propose(
        self,
        number: int,
        observed_units: np.ndarray,
        observed_values: np.ndarray,
        pending_units: np.ndarray | None = None,
    ) -> Proposal:
        """The design for trial ``number``.

        observed_units: (n, d) unit points of evaluated designs; observed_values: (n,), to be
        maximized; pending_units: (p, d) points being evaluated (or None).
        """
        observed_values = np.asarray(observed_values, dtype=float).reshape(-1)
        if number < self.settings.n_init or observed_values.size < 2:
            return self.sobol_point(number)
        # One BLAS thread: L-BFGS-B's many small BLAS calls otherwise fight torch's threads
        # for the cores and run several times slower.
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"):
            # BoTorch's advice to prefer LogEI over EI, and jitter notices: both expected here.
            warnings.simplefilter("ignore")
            return self._propose_bo(number, observed_units, observed_values, pending_units)

    def _propose_bo(self, number, observed_units, observed_values, pending_units) -> Proposal:
        model = self.fit(observed_units, observed_values, number)
        scale = self._scale
        train_x = torch.as_tensor(observed_units, dtype=DTYPE) * scale
        if self.settings.noisy and not self.settings.paper:
            with torch.no_grad():
                scores = model.posterior(train_x).mean.reshape(-1)
        else:
            scores = torch.as_tensor(observed_values, dtype=DTYPE)
        best_f = float(scores.max())
        incumbents = None
        if self.settings.n_incumbents and not self.settings.paper:
            top = scores.topk(min(self.settings.n_incumbents, scores.numel())).indices
            incumbents = train_x[top]
        pending = None
        if pending_units is not None and len(pending_units):
            pending = torch.as_tensor(np.asarray(pending_units), dtype=DTYPE) * scale
        acquisition = make_acquisition(model, self.acq_settings, best_f, pending, seed=self.seed + number)
        bounds = torch.stack([torch.zeros_like(scale), scale])
        x, _ = maximize_mixed(
            acquisition,
            bounds,
            self._integer_columns,
            self._integer_grid,
            raw_samples=self.settings.raw_samples,
            n_restarts=self.settings.n_restarts,
            seed=self.seed * 100_003 + number,
            exclude=pending,
            incumbents=incumbents,
        )
        unit = (x / scale).numpy()
        design = self._design_from_unit(unit)
        if not self.settings.paper:
            unit = self.space.to_unit(design)
        return Proposal(design=design, unit=unit, phase="bo")

    def fit(self, observed_units: np.ndarray, observed_values: np.ndarray, number: int = 0):
        """The fitted GP on (n, d) unit points and (n,) values (maximization)."""
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"):
            warnings.simplefilter("ignore")
            return self._fit(observed_units, observed_values, number)

    def _fit(self, observed_units, observed_values, number):
        train_x = torch.as_tensor(np.asarray(observed_units), dtype=DTYPE) * self._scale
        train_y = torch.as_tensor(np.asarray(observed_values, dtype=float), dtype=DTYPE).reshape(-1, 1)
        return fit_surrogate(train_x, train_y, self.gp_settings, seed=self.seed + number)

    def best_index(self, observed_units: np.ndarray, observed_values: np.ndarray) -> int:
        """Index of the best evaluated design: by posterior mean when noisy, else observed value."""
        observed_values = np.asarray(observed_values, dtype=float).reshape(-1)
        if not self.settings.noisy or observed_values.size < 3:
            return int(np.argmax(observed_values))
        model = self.fit(observed_units, observed_values)
        train_x = torch.as_tensor(np.asarray(observed_units), dtype=DTYPE) * self._scale
        with torch.no_grad():
            mean = model.posterior(train_x).mean.reshape(-1)
        return int(mean.argmax())

    def posterior_mean(self, observed_units: np.ndarray, observed_values: np.ndarray, index: int) -> float:
        """The posterior mean (maximization sign) at evaluated point ``index``."""
        model = self.fit(observed_units, observed_values)
        x = torch.as_tensor(np.asarray(observed_units)[index : index + 1], dtype=DTYPE) * self._scale
        with torch.no_grad():
            return float(model.posterior(x).mean)
