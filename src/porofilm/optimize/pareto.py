"""Several objectives at once: an Optuna sampler that searches for the Pareto front.

:class:`ParetoSampler` is an ``optuna.samplers.BaseSampler`` for multi-objective studies
(``optuna.create_study(directions=[...])``): a scrambled Sobol start, then one GP per objective
(porofilm's recipe, :mod:`porofilm.optimize.gp`) and BoTorch's noisy expected hypervolume
improvement in log form (qLogNEHVI; Daulton et al. 2021, Ament et al. 2023), maximized with
the integer parameters enumerated exactly (:func:`porofilm.optimize.maximize.maximize_mixed`)::

    sampler = ParetoSampler(space, ParetoSettings(n_init=8), seed=0)
    study = optuna.create_study(directions=["maximize", "minimize"], sampler=sampler)
    study.optimize(f, n_trials=40)  # f returns (n_bio, solid_fraction)

Known constraints (``feasible``: design -> bool, e.g. a printer's smallest feature from the
scaffold's geometry) are never violated by a proposal, as in the single-objective samplers:
trial k of the start is the k-th feasible Sobol point and the acquisition search skips
rejected candidates. Outcome constraints (``constraints``: bounds on quantities known only
after a run, e.g. a minimum of biomass) are modelled as BoTorch does: one GP per constraint on
its slack (:meth:`porofilm.optimize.constraints.Constraint.slack`, read from each trial's user
attr of the quantity), and qLogNEHVI weights the hypervolume gain by the probability that
every slack is positive; the reference point is inferred from the feasible trials. The
schedule of pending
points is that of the single-objective samplers (:mod:`porofilm.optimize.sampler`): with
``concurrency`` c, trial k observes the COMPLETE trials numbered k - c and below and treats
the later ones, and any still running, as pending (``X_pending``). A proposal is a function of
the seed, the space, the trial number and the study's trials.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import optuna
import torch
from optuna.distributions import BaseDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.study import StudyDirection
from optuna.trial import FrozenTrial
from threadpoolctl import threadpool_limits

from porofilm.errors import InputError
from porofilm.fronts import reference_point as inferred_reference_point
from porofilm.optimize.constraints import Constraint
from porofilm.optimize.gp import DTYPE, GPSettings, fit_surrogate
from porofilm.optimize.maximize import maximize_mixed
from porofilm.optimize.sampler import (
    BayesianSampler,
    SamplerSettings,
    check_sampler_arguments,
    scheduled_trials,
    set_trial_user_attr,
    space_distributions,
)
from porofilm.optimize.space import DesignSpace
from porofilm.torch_threads import torch_threads as using_torch_threads
from porofilm.validation import check_int_range

Design = Mapping[str, int | float]


@dataclass(frozen=True)
class ParetoSettings:
    """How :class:`ParetoSampler` chooses designs.

    n_init: Sobol start points before BO begins. raw_samples / n_restarts: the acquisition
    search (:func:`~porofilm.optimize.maximize.maximize_mixed`). mc_samples: quasi-Monte Carlo
    draws of the posterior in qLogNEHVI. noisy: learn each objective's noise (simulations);
    else interpolate. reference_point: one value per objective in the study's own units and
    directions, the worst value still worth anything (None: inferred from the observed front by
    :func:`porofilm.fronts.reference_point`, the rule the report uses too).
    """

    n_init: int = 10
    raw_samples: int = 1024
    n_restarts: int = 6
    mc_samples: int = 128
    noisy: bool = True
    fit_restarts: int = 2
    reference_point: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        check_int_range("n_init", self.n_init, 1, 100_000)
        check_int_range("raw_samples", self.raw_samples, 1, 1 << 20)
        check_int_range("n_restarts", self.n_restarts, 1, 10_000)
        check_int_range("mc_samples", self.mc_samples, 8, 1 << 16)
        check_int_range("fit_restarts", self.fit_restarts, 1, 100)
        if self.reference_point is not None:
            point = tuple(self.reference_point)
            if len(point) < 2 or not all(isinstance(v, int | float) and math.isfinite(v) for v in point):
                raise InputError("reference_point", self.reference_point, "must be two or more finite numbers")


class ParetoSampler(BaseSampler):
    """Multi-objective BO (qLogNEHVI) over a :class:`DesignSpace` as an Optuna sampler.

    space: the design space; settings: :class:`ParetoSettings`; seed: Sobol scrambling, fits
    and acquisition draws; concurrency: c of the schedule (module docstring); feasible: known
    constraint, design -> bool (None: every design is allowed); constraints: outcome
    constraints (module docstring); torch_threads: torch threads while fitting (1 keeps the
    proposals independent of the host).
    """

    def __init__(
        self,
        space: DesignSpace,
        settings: ParetoSettings | None = None,
        seed: int = 0,
        *,
        concurrency: int = 1,
        feasible: Callable[[Design], bool] | None = None,
        torch_threads: int | None = 1,
        constraints: Sequence[Constraint] = (),
    ) -> None:
        if not isinstance(space, DesignSpace):
            raise InputError("space", space, "must be a DesignSpace")
        settings = settings if settings is not None else ParetoSettings()
        if not isinstance(settings, ParetoSettings):
            raise InputError("settings", settings, "must be a ParetoSettings")
        self.seed, self.concurrency, self.torch_threads = check_sampler_arguments(
            space, seed, concurrency, torch_threads, feasible)
        if not all(isinstance(c, Constraint) for c in constraints):
            raise InputError("constraints", constraints, "must be Constraint objects")
        self.space = space
        self.settings = settings
        self.feasible = feasible
        self.constraints = tuple(constraints)
        self.gp_settings = GPSettings(noisy=settings.noisy, fit_restarts=settings.fit_restarts)
        # the Sobol start and the feasibility of candidates, as the single-objective samplers have them
        self._start = BayesianSampler(space, SamplerSettings(n_init=settings.n_init), self.seed, feasible=feasible)

    # -- the Optuna protocol -----------------------------------------------------------
    def infer_relative_search_space(self, study: optuna.Study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        return space_distributions(self.space)

    def sample_relative(self, study: optuna.Study, trial: FrozenTrial,
                        search_space: dict[str, BaseDistribution]) -> dict[str, int | float]:
        if len(study.directions) < 2:
            raise InputError("study", study.study_name, "ParetoSampler needs two or more objectives (directions)")
        if "fixed_params" in trial.system_attrs or set(self.space.names) <= set(trial.params):
            return {}
        units, values, pending = self.history(study, trial.number)
        signs = tuple(-1.0 if d == StudyDirection.MINIMIZE else 1.0 for d in study.directions)
        design, phase = self.propose(trial.number, units, values, pending, signs)
        set_trial_user_attr(study, trial, "phase", phase)
        return design

    def sample_independent(self, study, trial, param_name, param_distribution):
        seed = int(np.random.SeedSequence([self.seed, trial.number, *param_name.encode()]).generate_state(1)[0])
        return RandomSampler(seed=seed).sample_independent(study, trial, param_name, param_distribution)

    # -- history -----------------------------------------------------------------------
    def history(self, study: optuna.Study, number: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(n, d) unit points and (n, m + k) outcomes of the observations trial ``number``
        conditions on, and its (p, d) pending points (or None). Outcomes: the m values in
        maximization signs, then the k constraint slacks (positive where satisfied; an
        observation lacking a constrained quantity is left out)."""
        signs = np.array([-1.0 if d == StudyDirection.MINIMIZE else 1.0 for d in study.directions])
        names = self.space.names
        observed, waiting = scheduled_trials(study, names, number, self.concurrency)
        observed = [t for t in observed if all(c.quantity in t.user_attrs for c in self.constraints)]
        units = [self.space.to_unit({name: t.params[name] for name in names}) for t in observed]
        outcomes = [[*(signs * np.asarray(t.values, dtype=float)), *(c.slack(t.user_attrs) for c in self.constraints)]
                    for t in observed]
        pending = [self.space.to_unit({name: t.params[name] for name in names}) for t in waiting]
        d, width = self.space.dim, signs.size + len(self.constraints)
        return (np.array(units, dtype=float).reshape(-1, d), np.array(outcomes, dtype=float).reshape(-1, width),
                np.array(pending, dtype=float).reshape(-1, d) if pending else None)

    # -- proposals ---------------------------------------------------------------------
    def sobol_design(self, index: int) -> dict[str, int | float]:
        """The ``index``-th feasible point of the scrambled Sobol sequence seeded with the seed
        (the single-objective samplers' start)."""
        return self._start.sobol_point(index).design

    def propose(self, number: int, units: np.ndarray, values: np.ndarray, pending: np.ndarray | None = None,
                signs: Sequence[float] | None = None) -> tuple[dict[str, int | float], str]:
        """(design, phase) for trial ``number`` from observations ``units`` (n, d) and
        ``values`` (n, m + k): the m objectives, maximized, then the k constraints' slacks;
        ``pending`` (p, d) unit points; ``signs``: +1 for a maximized, -1 for a minimized
        objective (how the settings' reference point is turned to maximization; default all +1)."""
        if number < self.settings.n_init or len(values) < 2:
            return self.sobol_design(number), "sobol"
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"), \
                using_torch_threads(self.torch_threads):
            warnings.simplefilter("ignore")
            return self._propose_bo(number, units, values, pending, signs), "bo"

    def fit(self, units: np.ndarray, values: np.ndarray, number: int = 0):
        """One GP per outcome (objective or constraint slack) on (n, d) unit points and (n, m)
        outcomes, as a ModelListGP."""
        from botorch.models import ModelListGP

        train_x = torch.as_tensor(units, dtype=DTYPE)
        models = [fit_surrogate(train_x, torch.as_tensor(values[:, [j]], dtype=DTYPE), self.gp_settings,
                                seed=self.seed + 7919 * j + number) for j in range(values.shape[1])]
        return ModelListGP(*models)

    def reference_point(self, values: np.ndarray, signs: Sequence[float] | None = None,
                        slacks: np.ndarray | None = None) -> torch.Tensor:
        """The reference point in maximization signs: the settings' (times ``signs``, +1 or -1
        per objective), else inferred from the front of ``values`` (n, m), among the rows
        whose ``slacks`` (n, k) are all >= 0 when any is."""
        if self.settings.reference_point is not None:
            signs = np.ones(values.shape[1]) if signs is None else np.asarray(signs, dtype=float)
            return torch.as_tensor(signs * np.asarray(self.settings.reference_point, dtype=float), dtype=DTYPE)
        if slacks is not None and slacks.size and (slacks >= 0).all(axis=1).any():
            values = values[(slacks >= 0).all(axis=1)]
        return torch.as_tensor(inferred_reference_point(values, ["maximize"] * values.shape[1]), dtype=DTYPE)

    def _propose_bo(self, number, units, values, pending, signs) -> dict[str, int | float]:
        from botorch.acquisition.multi_objective.logei import qLogNoisyExpectedHypervolumeImprovement
        from botorch.acquisition.multi_objective.objective import IdentityMCMultiOutputObjective
        from botorch.sampling import SobolQMCNormalSampler

        m = values.shape[1] - len(self.constraints)
        if self.settings.reference_point is not None and len(self.settings.reference_point) != m:
            raise InputError("reference_point", self.settings.reference_point,
                             f"must give one value per objective ({m})")
        model = self.fit(units, values, number)
        train_x = torch.as_tensor(units, dtype=DTYPE)
        pending_x = torch.as_tensor(pending, dtype=DTYPE) if pending is not None else None
        acquisition = qLogNoisyExpectedHypervolumeImprovement(
            model, ref_point=self.reference_point(values[:, :m], signs, values[:, m:]), X_baseline=train_x,
            sampler=SobolQMCNormalSampler(torch.Size([self.settings.mc_samples]), seed=self.seed + number),
            objective=IdentityMCMultiOutputObjective(outcomes=list(range(m))) if self.constraints else None,
            constraints=[functools.partial(_violation, column=m + j) for j in range(len(self.constraints))] or None,
            X_pending=pending_x, prune_baseline=True,
        )
        space = self.space
        bounds = torch.stack([torch.zeros(space.dim, dtype=DTYPE), torch.ones(space.dim, dtype=DTYPE)])
        x, _ = maximize_mixed(
            acquisition, bounds, space.integer_columns, torch.as_tensor(space.integer_grid_unit(), dtype=DTYPE),
            raw_samples=self.settings.raw_samples, n_restarts=self.settings.n_restarts,
            seed=self.seed * 100_003 + number, exclude=pending_x,
            feasible=None if self.feasible is None else self._start.feasible_points,
        )
        return space.from_unit(x.numpy())


def _violation(samples: torch.Tensor, column: int) -> torch.Tensor:
    """A BoTorch outcome constraint: minus the sampled slack in ``column`` (negative where
    satisfied), shape ``samples.shape[:-1]``."""
    return -samples[..., column]
