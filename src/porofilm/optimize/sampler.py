"""Choosing the next design: Optuna samplers with a scrambled Sobol start, then GP-based BO.

Two samplers, both ``optuna.samplers.BaseSampler``: :class:`BayesianSampler` (porofilm's
acquisitions ``logei``, ``ei``, ``ucb``) and :class:`SeedRecipeSampler` (``paper-ei``,
``paper-ucb``, the seed study's recipe). Either works in a user's own Optuna code::

    sampler = BayesianSampler(space, SamplerSettings(n_init=8, noisy=False), seed=0)
    study = optuna.create_study(sampler=sampler, direction="minimize")
    study.optimize(f, n_trials=30)  # f suggests the space's parameters

and porofilm's study loop (:func:`porofilm.optimize.optimize`) uses them the same way, through
``study.ask``. A sampler keeps no state between trials: the design of trial k is a function
of the seed, the space, k and the study's trials, so any process that reads the same study
proposes the same design.

Schedule. With ``concurrency`` c, trial k conditions on the COMPLETE trials numbered k - c
and below as observations, and on the trials numbered k - c + 1 .. k - 1, as well as any
earlier trial still RUNNING, as pending points (BoTorch ``X_pending``; no constant liar).
porofilm's loop sets c to its number of evaluations at once and waits for trial k - c
before it asks for trial k, which makes a study independent of timing. In a plain
``study.optimize`` with one job (c = 1) every earlier trial is finished.

Each sampled trial gets the user attrs ``phase`` ("sobol" or "bo") and, in the seed recipe,
``relaxed_NAME`` for each integer parameter (the continuous value its design floored).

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

Known-infeasible designs. With ``feasible`` (a callable design -> bool, e.g.
:meth:`porofilm.objective.FamilyObjective.feasible`, False where geometry alone says the
value is known, a scaffold whose pores block every cell) no rejected design is proposed:
trial ``number`` of the start takes the ``number``-th feasible point of the Sobol sequence,
and the acquisition is maximized over feasible designs only. The callable is asked about
every candidate the acquisition search scores (a few thousand per proposal), so it should
cost well under a millisecond.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import optuna
import torch
from optuna.distributions import BaseDistribution, FloatDistribution, IntDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.study import StudyDirection
from optuna.trial import FrozenTrial, TrialState
from scipy.stats import qmc
from threadpoolctl import threadpool_limits

from porofilm.errors import InputError
from porofilm.optimize.acquisition import AcquisitionSettings, make_acquisition
from porofilm.optimize.gp import DTYPE, GPSettings, fit_surrogate
from porofilm.optimize.maximize import maximize_mixed
from porofilm.optimize.space import DesignSpace, FloatParam, IntParam
from porofilm.optimize.warping import WARPINGS, warp_values
from porofilm.torch_threads import torch_threads as using_torch_threads
from porofilm.validation import check_choice, check_int_range, check_non_negative

ACQUISITIONS = ("logei", "ei", "ucb", "lognei", "paper-ei", "paper-ucb")
RELAXED_PREFIX = "relaxed_"
FeasibleDesign = Callable[[Mapping[str, int | float]], bool]
"""design -> False where the design must not be proposed (its value is known without a run)."""
_SOBOL_SEARCH_LIMIT = 1 << 12


DEFAULT_WARPING = "power"
"""The output warping of porofilm's acquisitions unless told (docs/optimize.md)."""


def default_acquisition(noisy: bool) -> str:
    """lognei for a stochastic objective, logei for a deterministic one.

    With noise, logei's plug-in incumbent (the best posterior mean) makes re-evaluating the
    incumbent look as good as anything new, and a study can spend most of its budget on one
    design; lognei scores no improvement of an evaluated design over itself. Without noise
    the incumbent is known exactly and the two agree, logei at lower cost (docs/optimize.md).
    """
    return "lognei" if noisy else "logei"


@dataclass(frozen=True)
class SamplerSettings:
    """How designs are chosen.

    acquisition: lognei (noisy EI), logei, ei, ucb, paper-ei or paper-ucb (the seed recipe);
        None (default): :func:`default_acquisition` of ``noisy``.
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
    output_warping: the monotone warping of the values the GP fits
        (:data:`porofilm.optimize.warping.WARPINGS`); None (default): :data:`DEFAULT_WARPING`,
        or ``none`` for the seed recipe, which fits the values as bayes_opt did.
    """

    acquisition: str | None = None
    n_init: int = 10
    xi: float = 1e-4
    kappa: float = 2.0
    raw_samples: int = 2048
    n_restarts: int = 10
    n_incumbents: int = 3
    fit_restarts: int = 2
    noisy: bool = True
    output_warping: str | None = None

    def __post_init__(self) -> None:
        if self.acquisition is None:
            object.__setattr__(self, "acquisition", default_acquisition(self.noisy))
        check_choice("acquisition", self.acquisition, ACQUISITIONS)
        check_int_range("n_init", self.n_init, 1, 100_000)
        check_non_negative("xi", self.xi)
        check_non_negative("kappa", self.kappa)
        check_int_range("raw_samples", self.raw_samples, 1, 1 << 20)
        check_int_range("n_restarts", self.n_restarts, 1, 10_000)
        check_int_range("n_incumbents", self.n_incumbents, 0, 1000)
        check_int_range("fit_restarts", self.fit_restarts, 1, 100)
        if self.output_warping is None:
            object.__setattr__(self, "output_warping", "none" if self.paper else DEFAULT_WARPING)
        check_choice("output_warping", self.output_warping, WARPINGS)
        if self.paper and self.output_warping != "none":
            raise InputError("output_warping", self.output_warping, "must be none for the seed recipe (paper-ei, paper-ucb)")

    @property
    def paper(self) -> bool:
        return self.acquisition.startswith("paper-")

    @property
    def kind(self) -> str:
        return self.acquisition.removeprefix("paper-")


@dataclass(frozen=True)
class Proposal:
    """A design to evaluate, its unit-cube point (shape (d,), relaxed in the seed recipe) and its phase."""

    design: dict[str, int | float]
    unit: np.ndarray
    phase: str


def space_distributions(space: DesignSpace) -> dict[str, BaseDistribution]:
    """The Optuna distributions of a design space, in its column order."""
    return {
        p.name: IntDistribution(p.low, p.high) if isinstance(p, IntParam) else FloatDistribution(p.low, p.high)
        for p in space.params
    }


def _supported(distribution: BaseDistribution) -> bool:
    if isinstance(distribution, IntDistribution):
        return not distribution.log and distribution.step == 1
    if isinstance(distribution, FloatDistribution):
        return not distribution.log and distribution.step is None and distribution.high > distribution.low
    return False


def _space_of(distributions: Mapping[str, BaseDistribution]) -> DesignSpace | None:
    params = []
    for name, d in distributions.items():
        if not _supported(d) or not name.isidentifier():
            continue
        params.append(IntParam(name, int(d.low), int(d.high)) if isinstance(d, IntDistribution) else FloatParam(name, d.low, d.high))
    return DesignSpace(tuple(params)) if params else None


def check_sampler_arguments(space, seed, concurrency, torch_threads, feasible) -> tuple[int, int, int | None]:
    """Check what every sampler is given (space: a DesignSpace or None; seed >= 0;
    concurrency >= 1; torch_threads >= 1 or None; feasible: callable or None); returns
    (seed, concurrency, torch_threads) as ints."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("seed", seed, "must be an integer >= 0")
    if space is not None and not isinstance(space, DesignSpace):
        raise InputError("space", space, "must be a DesignSpace or None")
    if feasible is not None and not callable(feasible):
        raise InputError("feasible", feasible, "must be a callable design -> bool, or None")
    concurrency = check_int_range("concurrency", concurrency, 1, 1 << 20)
    threads = None if torch_threads is None else check_int_range("torch_threads", torch_threads, 1, 4096)
    return int(seed), concurrency, threads


def scheduled_trials(study: optuna.Study, names, number: int, concurrency: int) -> tuple[list[FrozenTrial], list[FrozenTrial]]:
    """(observed, pending) trials of trial ``number`` under the schedule (module docstring):
    the COMPLETE trials numbered ``number - concurrency`` and below, and the later ones and any
    still RUNNING or WAITING, in trial order; trials whose params lack one of ``names`` are
    left out."""
    observed, pending = [], []
    for t in study.get_trials(deepcopy=False):
        if t.number >= number or not set(names) <= set(t.params):
            continue
        if t.number <= number - concurrency and t.state == TrialState.COMPLETE:
            observed.append(t)
        elif t.number > number - concurrency or t.state in (TrialState.RUNNING, TrialState.WAITING):
            pending.append(t)
    return observed, pending


def set_trial_user_attr(study: optuna.Study, trial: FrozenTrial, key: str, value: object) -> None:
    """Record a user attr on the trial a sampler is proposing for."""
    # Optuna gives a sampler only the FrozenTrial; its own samplers record per-trial state
    # through the storage in the same way.
    study._storage.set_trial_user_attr(trial._trial_id, key, value)


class _DesignSampler(BaseSampler):
    """What both samplers share: the search space, the schedule, the Sobol start, the GP fit.

    space: the design space (its parameter order fixes the Sobol columns), or None to use
        the parameters every finished trial suggested, sorted by name (a trial before the
        first finished one is drawn uniformly at random). Parameters outside the space, and
        log, stepped or categorical ones, are drawn uniformly at random (seeded by the
        sampler seed and trial number).
    settings: :class:`SamplerSettings`; seed: the study seed (Sobol scrambling, fit and
        acquisition seeds); concurrency: c of the schedule (module docstring), >= 1.
    torch_threads: torch threads while fitting and proposing (restored after; None leaves
        torch alone). The default, 1, makes the designs independent of the host's core
        count (a sum over threads rounds differently) and is fastest for small GPs.
    feasible: design -> bool, or None (every design feasible); rejected designs are never
        proposed (module docstring). It must be picklable where the sampler is.
    """

    _paper = False

    def __init__(
        self,
        space: DesignSpace | None = None,
        settings: SamplerSettings | None = None,
        seed: int = 0,
        *,
        concurrency: int = 1,
        torch_threads: int | None = 1,
        feasible: FeasibleDesign | None = None,
    ) -> None:
        settings = settings if settings is not None else self._default_settings()
        if not isinstance(settings, SamplerSettings):
            raise InputError("settings", settings, "must be a SamplerSettings")
        if settings.paper != self._paper:
            allowed = "paper-ei or paper-ucb" if self._paper else "lognei, logei, ei or ucb"
            raise InputError("acquisition", settings.acquisition, f"{type(self).__name__} takes {allowed}")
        self.seed, self.concurrency, self.torch_threads = check_sampler_arguments(
            space, seed, concurrency, torch_threads, feasible)
        self.space = space
        self.settings = settings
        self.feasible = feasible
        self.gp_settings = GPSettings(paper=settings.paper, noisy=settings.noisy, fit_restarts=settings.fit_restarts)
        self.acq_settings = AcquisitionSettings(kind=settings.kind, xi=settings.xi, kappa=settings.kappa)
        self._bound: dict[DesignSpace, _DesignSampler] = {}
        if space is not None:
            self._scale, self._integer_columns, self._integer_grid = self._coordinates(space)

    @staticmethod
    def _default_settings() -> SamplerSettings:
        return SamplerSettings()

    def _coordinates(self, space: DesignSpace) -> tuple[torch.Tensor, tuple[int, ...], torch.Tensor]:
        return torch.ones(space.dim, dtype=DTYPE), space.integer_columns, torch.as_tensor(space.integer_grid_unit(), dtype=DTYPE)

    def _for(self, space: DesignSpace) -> _DesignSampler:
        if self.space == space:
            return self
        if space not in self._bound:
            self._bound[space] = type(self)(
                space, self.settings, self.seed, concurrency=self.concurrency, torch_threads=self.torch_threads,
                feasible=self.feasible,
            )
        return self._bound[space]

    # -- the Optuna protocol -----------------------------------------------------------
    def infer_relative_search_space(self, study: optuna.Study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        if self.space is not None:
            return space_distributions(self.space)
        inferred = optuna.search_space.intersection_search_space(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        return {name: d for name, d in inferred.items() if _supported(d) and name.isidentifier()}

    def sample_relative(
        self, study: optuna.Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]
    ) -> dict[str, int | float]:
        if len(study.directions) > 1:
            raise InputError("study", study.study_name, f"{type(self).__name__} optimizes a single objective")
        if "fixed_params" in trial.system_attrs:
            return {}  # an enqueued trial: its design is given
        space = self.space if self.space is not None else _space_of(search_space)
        if space is None or set(space.names) <= set(trial.params):
            return {}  # nothing to model, or a trial whose design is already recorded
        sampler = self._for(space)
        units, values, pending = sampler.history(study, trial.number)
        proposal = sampler.propose(trial.number, units, values, pending)
        set_trial_user_attr(study, trial, "phase", proposal.phase)
        for name, value in sampler.relaxed_values(proposal).items():
            set_trial_user_attr(study, trial, RELAXED_PREFIX + name, value)
        return proposal.design

    def sample_independent(
        self, study: optuna.Study, trial: FrozenTrial, param_name: str, param_distribution: BaseDistribution
    ) -> object:
        seed = int(np.random.SeedSequence([self.seed, trial.number, *param_name.encode()]).generate_state(1)[0])
        return RandomSampler(seed=seed).sample_independent(study, trial, param_name, param_distribution)

    # -- the study's history -----------------------------------------------------------
    def history(self, study: optuna.Study, number: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """What trial ``number`` conditions on under the schedule (module docstring).

        Returns the (n, d) unit points and (n,) values of the observations (maximization
        sign: negated for a minimized study) and the (p, d) pending unit points (or None).
        Trials whose params do not cover the space are left out.
        """
        space = self.space
        sign = -1.0 if study.direction == StudyDirection.MINIMIZE else 1.0
        observed, waiting = scheduled_trials(study, space.names, number, self.concurrency)
        units = [self.trial_unit(t) for t in observed]
        values = [sign * float(t.value) for t in observed]
        pending = [self.trial_unit(t) for t in waiting]
        return (
            np.array(units, dtype=float).reshape(-1, space.dim),
            np.array(values, dtype=float),
            np.array(pending, dtype=float).reshape(-1, space.dim) if pending else None,
        )

    def trial_unit(self, trial: FrozenTrial) -> np.ndarray:
        """The unit point, shape (d,), of a trial's design (relaxed values from its user attrs)."""
        return self.unit_of({name: trial.params[name] for name in self.space.names}, trial.user_attrs)

    # -- coordinates -------------------------------------------------------------------
    def unit_of(self, design: Mapping[str, int | float], attrs: Mapping[str, object] | None = None) -> np.ndarray:
        """The unit-cube point, shape (d,), of an evaluated design."""
        return self.space.to_unit(design)

    def relaxed_values(self, proposal: Proposal) -> dict[str, float]:
        """The continuous values of the integer parameters in the seed recipe (else empty)."""
        return {}

    def _sobol_unit(self, u: np.ndarray, design: dict[str, int | float]) -> np.ndarray:
        return self.space.to_unit(design)

    def _design_and_unit(self, u: np.ndarray) -> tuple[dict[str, int | float], np.ndarray]:
        design = self.space.from_unit(u)
        return design, self.space.to_unit(design)

    # -- proposals ---------------------------------------------------------------------
    def sobol_point(self, index: int) -> Proposal:
        """Point ``index`` of the scrambled Sobol sequence seeded with the study seed; with
        ``feasible``, the ``index``-th of its points that is feasible."""
        accept = self.feasible or (lambda design: True)
        count = 1 << max(0, math.ceil(math.log2(index + 1)))
        while count <= _SOBOL_SEARCH_LIMIT:
            found = -1
            for u in qmc.Sobol(self.space.dim, scramble=True, seed=self.seed).random(count):
                design = self.space.from_uniform(u)
                found += bool(accept(design))
                if found == index:
                    return Proposal(design=design, unit=self._sobol_unit(u, design), phase="sobol")
            count *= 2
        raise InputError("feasible", self.feasible, f"accepts fewer than {index + 1} of {_SOBOL_SEARCH_LIMIT} Sobol designs")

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
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"), using_torch_threads(self.torch_threads):
            # BoTorch's advice to prefer LogEI over EI, and jitter notices: both expected here.
            warnings.simplefilter("ignore")
            return self._propose_bo(number, observed_units, observed_values, pending_units)

    @property
    def _n_incumbents(self) -> int:
        return self.settings.n_incumbents

    def _incumbent_scores(self, model, train_x: torch.Tensor, observed_values: np.ndarray) -> torch.Tensor:
        if self.settings.noisy:
            with torch.no_grad():
                return model.posterior(train_x).mean.reshape(-1)
        return torch.as_tensor(observed_values, dtype=DTYPE)

    def _propose_bo(self, number, observed_units, observed_values, pending_units) -> Proposal:
        observed_values = warp_values(observed_values, self.settings.output_warping)
        model = self.fit(observed_units, observed_values, number)
        scale = self._scale
        train_x = torch.as_tensor(np.asarray(observed_units), dtype=DTYPE) * scale
        scores = self._incumbent_scores(model, train_x, observed_values)
        best_f = float(scores.max())
        incumbents = None
        if self._n_incumbents:
            top = scores.topk(min(self._n_incumbents, scores.numel())).indices
            incumbents = train_x[top]
        pending = None
        if pending_units is not None and len(pending_units):
            pending = torch.as_tensor(np.asarray(pending_units), dtype=DTYPE) * scale
        acquisition = make_acquisition(model, self.acq_settings, best_f, pending, seed=self.seed + number, baseline=train_x)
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
            feasible=None if self.feasible is None else self.feasible_points,
        )
        design, unit = self._design_and_unit((x / scale).numpy())
        return Proposal(design=design, unit=unit, phase="bo")

    def feasible_points(self, x: torch.Tensor) -> torch.Tensor:
        """(c,) booleans: which model-coordinate points (c, d) are feasible designs."""
        units = (x / self._scale).numpy()
        known: dict[tuple, bool] = {}
        out = torch.empty(units.shape[0], dtype=torch.bool)
        for row, u in enumerate(units):
            design = self._design_and_unit(u)[0]
            key = tuple(design.values())
            if key not in known:
                known[key] = bool(self.feasible(design))
            out[row] = known[key]
        return out

    def fit(self, observed_units: np.ndarray, observed_values: np.ndarray, number: int = 0):
        """The fitted GP on (n, d) unit points and (n,) values (maximization)."""
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"), using_torch_threads(self.torch_threads):
            warnings.simplefilter("ignore")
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


class BayesianSampler(_DesignSampler):
    """porofilm's GP sampler (acquisitions ``lognei``, ``logei``, ``ei``, ``ucb``) as an Optuna sampler.

    An integer parameter sits on the grid u = (k - low) / (high - low) of the unit cube and its
    values are enumerated exactly when the acquisition is maximized. The GP fits the observed
    values through ``settings.output_warping`` (:mod:`porofilm.optimize.warping`). When noisy,
    f* is the best posterior mean at the evaluated designs, else the best observed value (both
    warped); the three best designs' neighbourhoods are searched as well. Arguments: see the
    base class (space, settings, seed, concurrency).
    """


class SeedRecipeSampler(_DesignSampler):
    """The seed study's recipe (bayes_opt; acquisitions ``paper-ei``, ``paper-ucb``) as an Optuna sampler.

    An integer parameter is relaxed: a continuous value v in [low, high + 1) is proposed, the
    design uses floor(v), and the GP sees v (kept as the trial's ``relaxed_NAME`` user attr;
    a trial without it counts as k + 0.5). The GP models raw coordinates (u times each
    parameter's span) with one length scale and a fixed noise of 1e-6; f* is the best
    observed value, and no incumbent neighbourhood is searched. Arguments: see the base class.
    """

    _paper = True

    @staticmethod
    def _default_settings() -> SamplerSettings:
        return SamplerSettings(acquisition="paper-ei")

    def _coordinates(self, space):
        scale = torch.tensor([p.high - p.low + (1 if isinstance(p, IntParam) else 0) for p in space.params], dtype=DTYPE)
        return scale, (), torch.zeros(1, 0, dtype=DTYPE)

    def unit_of(self, design, attrs=None):
        attrs = attrs or {}
        u = []
        for p in self.space.params:
            if isinstance(p, IntParam):
                value = attrs.get(RELAXED_PREFIX + p.name, design[p.name] + 0.5)
                u.append((float(value) - p.low) / (p.high - p.low + 1))
            else:
                u.append(p.to_unit(design[p.name]))
        return np.array(u, dtype=float)

    def relaxed_values(self, proposal):
        return {
            p.name: float(p.low + proposal.unit[i] * (p.high - p.low + 1))
            for i, p in enumerate(self.space.params)
            if isinstance(p, IntParam)
        }

    def _sobol_unit(self, u, design):
        unit = u.copy()
        for i, p in enumerate(self.space.params):
            if not isinstance(p, IntParam):
                unit[i] = p.to_unit(design[p.name])
        return unit

    def _design_and_unit(self, u):
        return self.space.from_uniform(np.clip(u, 0.0, 1.0 - 1e-12)), u

    _n_incumbents = 0

    def _incumbent_scores(self, model, train_x, observed_values):
        return torch.as_tensor(observed_values, dtype=DTYPE)


def make_sampler(
    space: DesignSpace | None,
    settings: SamplerSettings,
    seed: int = 0,
    *,
    concurrency: int = 1,
    torch_threads: int | None = 1,
    feasible: FeasibleDesign | None = None,
) -> BayesianSampler | SeedRecipeSampler:
    """The sampler of ``settings.acquisition``: the seed recipe for ``paper-*``, else porofilm's."""
    cls = SeedRecipeSampler if settings.paper else BayesianSampler
    return cls(space, settings, seed, concurrency=concurrency, torch_threads=torch_threads, feasible=feasible)
