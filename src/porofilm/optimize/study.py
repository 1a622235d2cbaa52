"""The design study on Optuna: ask a design, evaluate it somewhere, tell the result.

The optimizer process is the only writer to the study. Each trial records its design (the
trial's params), its value, and as user attrs its ``seed``, ``phase`` ("sobol" or "bo"),
``wall_s``, ``host`` and ``worker`` that ran it, ``error`` when it failed, and every entry of
the objective's info (e.g. ``run_dir``) and quantities (e.g. ``n_bio``, ``solid_fraction``).

Seeds. Trial ``k`` of a study with seed ``s`` is evaluated with the seed
``numpy.random.SeedSequence([s, k]).generate_state(1)[0]``, an integer in [0, 2^32).

Designs. The study's sampler (:mod:`porofilm.optimize.sampler`, an Optuna sampler) proposes
each trial's design when the loop asks the study for a trial; the loop only decides when to ask.

Schedule. With ``c`` evaluations allowed at once, the design of trial k (past the Sobol
start) conditions on the finished trials numbered k - c and below as observations and on
trials k - c + 1 .. k - 1 as pending points; the loop waits, if need be, for trial k - c to
finish before it asks for trial k. A study therefore gets the same designs, seeds and values
whatever the executor, the timing, or how often it was interrupted and resumed: only ``c``
and the seed matter.

Several objectives. With ``objectives`` (quantity names and directions, e.g. ``{"n_bio":
"maximize", "solid_fraction": "minimize"}``) the study is an Optuna multi-objective study
(``directions``) whose trial values are the objective's named ``quantities``
(:class:`porofilm.evaluation.EvaluationResult`); the sampler is
:class:`porofilm.optimize.pareto.ParetoSampler` (qLogNEHVI); the schedule, executors, seeds
and resume are as above. A trial whose result lacks a named quantity, or gives a non-finite
one, fails. Every quantity an objective gives is recorded as a user attr. Constraints
(:class:`porofilm.optimize.constraints.Constraint`) on a quantity the objective knows before
evaluating (its ``known_quantities(params)``, e.g. the geometry of a family design) restrict
the designs proposed; the others bound outcomes: the sampler models them, and each trial
records them as Optuna constraints (``trial.set_constraint``, <= 0 where satisfied), so that
``study.best_trials`` is the feasible front.

Resume. Opening an existing study continues it: finished trials are kept, trials left
RUNNING (or WAITING) by a crashed or killed process are evaluated again with their recorded
design and seed (a trial whose process died while its design was being proposed gets that
proposal again), and new trials are added until the study holds ``budget`` trials.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import optuna
from optuna.trial import FrozenTrial, TrialState

from porofilm.errors import InputError
from porofilm.evaluation import Objective
from porofilm.fronts import non_dominated, recorded_reference_point
from porofilm.optimize.constraints import Constraint
from porofilm.optimize.executors import InlineExecutor, Outcome, ProcessExecutor
from porofilm.optimize.pareto import ParetoSampler, ParetoSettings
from porofilm.optimize.sampler import (
    ACQUISITIONS,
    SamplerSettings,
    default_acquisition,
    make_sampler,
    space_distributions,
)
from porofilm.optimize.space import DesignSpace, IntParam
from porofilm.storage import check_storage_url, opening
from porofilm.validation import check_choice, check_int_range, check_positive
from porofilm.torch_threads import torch_threads as using_torch_threads

DIRECTIONS = ("maximize", "minimize")
PARETO_ACQUISITION = "qlognehvi"
"""The acquisition of a study of several objectives (:mod:`porofilm.optimize.pareto`)."""


def evaluation_seed(study_seed: int, number: int) -> int:
    """The seed of trial ``number`` in a study seeded with ``study_seed``."""
    return int(np.random.SeedSequence([int(study_seed), int(number)]).generate_state(1)[0])


def open_storage(url: str | None):
    """An Optuna storage from a URL.

    None: in memory. ``journal:PATH`` or a path ending in ``.log``: a journal file (for shared
    cluster file systems without a database server). Anything else is passed to Optuna as a
    database URL: ``sqlite:///study.db``, ``postgresql://user:pass@host/db``, ...
    """
    if url is None:
        return optuna.storages.InMemoryStorage()
    check_storage_url(url)
    if url.startswith("journal:") or url.endswith(".log"):
        from optuna.storages.journal import JournalFileBackend

        path = url.removeprefix("journal:")
        return optuna.storages.JournalStorage(JournalFileBackend(path))
    return url


@dataclass(frozen=True)
class FinishedTrial:
    """A trial that has just ended: its design, value (None when it failed, and with several
    objectives), its values in the objectives' order (None when it failed), the evaluation's
    wall time (s) and, for a failed one, the error."""

    number: int
    design: dict[str, int | float]
    value: float | None
    wall_s: float
    error: str | None = None
    values: tuple[float, ...] | None = None


@dataclass(frozen=True)
class StudyProgress:
    """Counts shown while a study runs; best_value is the best observed value so far (None
    with several objectives, where ``front_size`` counts the non-dominated trials);
    ``finished``: the trials that ended since the previous report."""

    budget: int
    complete: int
    failed: int
    running: int
    best_value: float | None
    finished: tuple[FinishedTrial, ...] = ()
    front_size: int | None = None


@dataclass(frozen=True)
class OptimizationResult:
    """best_params/best_value: the best evaluated design (by posterior mean when noisy).
    With several objectives no design is best (best_params and best_trial None, best_value
    nan) and ``front`` holds the feasible non-dominated trials."""

    best_params: dict[str, int | float] | None
    best_value: float
    best_trial: int | None
    trials: list[FrozenTrial] = field(repr=False)
    study: optuna.Study = field(repr=False)
    front: tuple[FrozenTrial, ...] = field(default=(), repr=False)


@dataclass(frozen=True)
class _Goals:
    """What a study's trial values are.

    names: () for one objective (the objective's value), else the quantities taken as the
    values; signs: +1 per maximized, -1 per minimized value; constraints: the outcome
    constraints recorded with each trial.
    """

    names: tuple[str, ...]
    signs: tuple[float, ...]
    constraints: tuple[Constraint, ...] = ()

    @property
    def several(self) -> bool:
        return bool(self.names)

    @property
    def directions(self) -> tuple[str, ...]:
        return tuple("maximize" if sign > 0 else "minimize" for sign in self.signs)

    def maximized(self, told):
        """A told value (float) or values (sequence) in maximization signs (a float or a tuple)."""
        if not self.several:
            return self.signs[0] * told
        return tuple(sign * v for sign, v in zip(self.signs, told, strict=True))

    def told(self, outcome: Outcome) -> tuple[float | list[float] | None, str | None]:
        """(what to tell the study, error): the value, or the named quantities' values."""
        if not self.several or outcome.error is not None:
            return outcome.value, outcome.error
        values = []
        for name in self.names + tuple(c.quantity for c in self.constraints):
            if name not in outcome.quantities:
                return None, f"the objective gave no {name!r} (it gave: {', '.join(sorted(outcome.quantities)) or 'nothing'})"
            if not math.isfinite(float(outcome.quantities[name])):
                return None, f"the objective gave {name} = {outcome.quantities[name]}"
            values.append(float(outcome.quantities[name]))
        return values[: len(self.names)], None


@dataclass
class _Record:
    design: dict[str, int | float] | None
    state: TrialState
    value: float | tuple[float, ...] | None = None


def _json_safe(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return str(value)


def optimize(
    objective: Objective,
    space: DesignSpace,
    budget: int,
    acquisition: str | None = None,
    seed: int = 0,
    storage: str | None = None,
    workers: int = 1,
    *,
    study_name: str | None = None,
    direction: str = "maximize",
    n_init: int = 10,
    noisy: bool = True,
    xi: float = 1e-4,
    kappa: float = 2.0,
    output_warping: str | None = None,
    timeout_s: float | None = None,
    executor=None,
    study_attrs: Mapping[str, object] | None = None,
    on_progress: Callable[[StudyProgress], None] | None = None,
    torch_threads: int | None = 1,
    feasible: Callable[[Mapping[str, int | float]], bool] | None = None,
    objectives: Mapping[str, str] | None = None,
    constraints: Sequence[Constraint] = (),
    reference_point: Sequence[float] | None = None,
) -> OptimizationResult:
    """Run (or resume) a study of ``budget`` trials and return the best design (with several
    objectives, the front).

    objective: ``objective(params, seed) -> float | EvaluationResult`` (porofilm.evaluation).
    storage: None (in memory), an Optuna database URL, or ``journal:PATH``.
    workers: evaluations at once. With workers = 1 and no time limit the objective runs in
        this process; otherwise in local worker processes (the objective must be picklable),
        unless ``executor`` (e.g. a DaskExecutor) is given.
    acquisition: one of :data:`~porofilm.optimize.sampler.ACQUISITIONS`; None: lognei when
        ``noisy``, else logei; with several objectives qlognehvi, the only one there.
    direction: "maximize" (the paper's N_bio) or "minimize".
    noisy: the objective is stochastic; the reported best is the best posterior mean.
    output_warping: the warping of the values the GP fits (:data:`porofilm.optimize.warping.WARPINGS`;
        None: the default of :class:`~porofilm.optimize.sampler.SamplerSettings`), recorded
        with the study; one objective only.
    timeout_s: an evaluation running longer becomes a FAIL trial.
    study_attrs: extra study user attrs ("family", "steps", "objective_kind", ...).
    torch_threads: torch threads while proposing (restored after); None leaves torch alone.
    feasible: design -> bool; designs it rejects are never proposed (their value is known
        without a run). None: the objective's own ``feasible`` method when it has one
        (:class:`porofilm.objective.FamilyObjective`: False where the pores block every cell).
    objectives: quantity name -> "maximize" or "minimize", two or more, in order (module
        docstring); None: one objective, the objective's value, to ``direction``.
    constraints: bounds on named quantities (module docstring): those the objective knows
        before evaluating join ``feasible``; bounds on outcomes need several objectives.
    reference_point: with several objectives, the worst value of each still worth anything,
        in the objectives' units (None: inferred from the observed front).
    """
    check_int_range("budget", budget, 1, 10_000_000)
    goals = _goals(objectives, direction, constraints)
    if acquisition is None:
        acquisition = PARETO_ACQUISITION if goals.several else default_acquisition(noisy)
    check_choice("acquisition", acquisition, (PARETO_ACQUISITION,) if goals.several else ACQUISITIONS)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("seed", seed, "must be an integer >= 0")
    workers = check_int_range("workers", workers, 1, 4096)
    if timeout_s is not None:
        check_positive("timeout_s", timeout_s, "s")
    if feasible is None:
        feasible = getattr(objective, "feasible", None)
    known, outcome_constraints = _split_constraints(objective, space, tuple(constraints))
    if outcome_constraints and not goals.several:
        raise InputError("constraint", str(outcome_constraints[0]),
                         "bounds a quantity known only after evaluating, which needs several objectives")
    goals = dataclasses.replace(goals, constraints=outcome_constraints)
    if output_warping is not None and goals.several:
        raise InputError("output_warping", output_warping, "applies to a study of one objective")
    if known:
        feasible = _KnownConstraints(feasible, objective.known_quantities, known)
    if goals.several:
        settings = ParetoSettings(n_init=n_init, noisy=noisy,
                                  reference_point=None if reference_point is None else tuple(reference_point))
    else:
        settings = SamplerSettings(acquisition=acquisition, n_init=n_init, xi=xi, kappa=kappa, noisy=noisy,
                                   output_warping=output_warping)
    if executor is None:
        executor = InlineExecutor() if workers == 1 and timeout_s is None else ProcessExecutor(workers)
    if goals.several:
        sampler = ParetoSampler(space, settings, seed, concurrency=executor.capacity, feasible=feasible,
                                torch_threads=torch_threads, constraints=outcome_constraints)
    else:
        sampler = make_sampler(space, settings, seed, concurrency=executor.capacity, torch_threads=torch_threads,
                               feasible=feasible)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        with opening(str(storage)):
            study = optuna.create_study(
                storage=open_storage(storage),
                study_name=study_name,
                directions=list(goals.directions),
                load_if_exists=True,
                sampler=sampler,
            )
        _check_and_set_attrs(study, space, acquisition, seed, goals, tuple(constraints), study_attrs,
                             settings.reference_point if goals.several else None,
                             None if goals.several else settings.output_warping)
        with using_torch_threads(torch_threads):
            _run(study, objective, space, sampler, executor, budget, seed, goals, timeout_s, on_progress)
            return _result(study, sampler, goals)
    finally:
        executor.close()


def _goals(objectives: Mapping[str, str] | None, direction: str, constraints) -> _Goals:
    """The study's goals from optimize's arguments (checked)."""
    for constraint in constraints:
        if not isinstance(constraint, Constraint):
            raise InputError("constraints", constraint, "must be Constraint objects (porofilm.optimize.constraints)")
    if objectives is None:
        check_choice("direction", direction, DIRECTIONS)
        return _Goals((), (1.0 if direction == "maximize" else -1.0,))
    if not isinstance(objectives, Mapping) or len(objectives) < 2:
        raise InputError("objectives", objectives, "must map two or more quantity names to maximize or minimize")
    for name, wanted in objectives.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise InputError("objectives", name, "must be quantity names (identifiers)")
        check_choice(f"objectives.{name}", wanted, DIRECTIONS)
    return _Goals(tuple(objectives), tuple(1.0 if d == "maximize" else -1.0 for d in objectives.values()))


def _split_constraints(objective, space: DesignSpace, constraints: tuple[Constraint, ...]):
    """(known, outcome) constraints: those on a quantity that the objective's
    ``known_quantities`` gives (asked about the middle of the space), and the others."""
    known_quantities = getattr(objective, "known_quantities", None)
    names = set(known_quantities(space.from_unit(np.full(space.dim, 0.5)))) if constraints and known_quantities else set()
    return tuple(c for c in constraints if c.quantity in names), tuple(c for c in constraints if c.quantity not in names)


@dataclass(frozen=True)
class _KnownConstraints:
    """design -> bool: the base ``feasible`` (None: every design) and every constraint holding
    on ``known_quantities(design)``; picklable when its parts are."""

    feasible: Callable[[Mapping[str, int | float]], bool] | None
    known_quantities: Callable[[Mapping[str, int | float]], Mapping[str, float]]
    constraints: tuple[Constraint, ...]

    def __call__(self, design: Mapping[str, int | float]) -> bool:
        if self.feasible is not None and not self.feasible(design):
            return False
        quantities = self.known_quantities(design)
        return all(c.holds(quantities) for c in self.constraints)


def _check_and_set_attrs(study, space, acquisition, seed, goals: _Goals, constraints, study_attrs,
                         reference_point=None, output_warping=None) -> None:
    """Refuse a study whose recorded settings differ from these, then record the missing ones
    (with several objectives also the reference point, "X,Y,..." or "inferred" when none is given,
    which the report's hypervolume uses; with one, the output warping)."""
    directions = tuple(d.name.lower() for d in study.directions)
    if directions != goals.directions:
        if not goals.several and len(directions) == 1:
            raise InputError("direction", goals.directions[0], f"the existing study is to {directions[0]}")
        raise InputError("objectives", ",".join(goals.names) or goals.directions[0],
                         f"the existing study {study.study_name!r} is to {', '.join(directions)}; use another study name")
    wanted: dict[str, object] = {"family": None, "steps": None, "objective_kind": "custom"}
    wanted.update(study_attrs or {})
    wanted.update({"acquisition": acquisition, "seed": seed, "parameters": ",".join(space.names)})
    checked = ["acquisition", "seed", "family", "parameters"]
    if goals.several:
        wanted["objectives"] = ",".join(f"{name}:{d}" for name, d in zip(goals.names, goals.directions, strict=True))
        wanted["constraints"] = "; ".join(str(c) for c in constraints)
        wanted["reference_point"] = recorded_reference_point(reference_point)
        checked += ["objectives", "constraints", "reference_point"]
    else:
        wanted["direction"] = goals.directions[0]
        wanted["output_warping"] = output_warping
        checked.append("output_warping")
    existing = study.user_attrs
    for key in checked:
        if key in existing and existing[key] != wanted[key]:
            raise InputError(
                key, wanted[key], f"the existing study {study.study_name!r} has {key} = {existing[key]!r}; use another study name"
            )
    for key, value in wanted.items():
        if key not in existing:
            study.set_user_attr(key, _json_safe(value))


def _reopen(study: optuna.Study, frozen: FrozenTrial) -> optuna.trial.Trial:
    """A RUNNING trial left by an interrupted process, to be evaluated again and told.

    Optuna has no public way to take over a trial another process started; this is the one
    place that uses the trial's storage id.
    """
    return optuna.trial.Trial(study, frozen._trial_id)


def _suggest_design(trial: optuna.trial.Trial, space: DesignSpace) -> dict[str, int | float]:
    """The trial's design: its recorded params, else the sampler's proposal for it."""
    return space.check(
        {
            p.name: trial.suggest_int(p.name, p.low, p.high) if isinstance(p, IntParam) else trial.suggest_float(p.name, p.low, p.high)
            for p in space.params
        }
    )


def _run(study, objective, space, sampler, executor, budget, seed, goals: _Goals, timeout_s, on_progress) -> None:
    distributions = space_distributions(space)
    for frozen in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        study.ask(distributions)  # a trial enqueued just before a crash: run it now
    records: dict[int, _Record] = {}
    trials: dict[int, optuna.trial.Trial] = {}
    rerun: list[int] = []
    for frozen in study.get_trials(deepcopy=False):
        design = space.check(frozen.params) if frozen.params else None
        told = frozen.values if goals.several else frozen.value
        value = goals.maximized(told) if frozen.state == TrialState.COMPLETE else None
        if frozen.state == TrialState.RUNNING:
            # Its recorded design, or, when the process died while proposing it, the proposal
            # again (the same: trials up to number - c were finished then and still are).
            trial = _reopen(study, frozen)
            design = _suggest_design(trial, space)
            if "seed" not in frozen.user_attrs:
                trial.set_user_attr("seed", evaluation_seed(seed, frozen.number))
            rerun.append(frozen.number)
            trials[frozen.number] = trial
        records[frozen.number] = _Record(design, frozen.state, value)
    next_number = len(records)
    capacity = executor.capacity
    running: dict[int, float] = {}

    finished: list[FinishedTrial] = []

    def report() -> None:
        if on_progress is None:
            return
        values = [r.value for r in records.values() if r.state == TrialState.COMPLETE]
        on_progress(
            StudyProgress(
                budget=max(budget, len(records)),
                complete=len(values),
                failed=sum(r.state == TrialState.FAIL for r in records.values()),
                running=len(running),
                best_value=goals.signs[0] * max(values) if values and not goals.several else None,
                finished=tuple(finished),
                front_size=int(non_dominated(values, ("maximize",) * len(goals.names)).sum()) if goals.several else None,
            )
        )
        finished.clear()

    def ended(number: int, outcome: Outcome, error: str | None) -> None:
        record = records[number]
        told = goals.maximized(record.value) if record.state == TrialState.COMPLETE else None
        values = None if told is None else (told if goals.several else (told,))
        finished.append(FinishedTrial(number, dict(record.design or {}), None if goals.several else told,
                                      float(outcome.wall_s), error, values))

    report()
    while True:
        while len(running) < capacity:
            if rerun:
                number = rerun.pop(0)
            elif next_number < budget:
                number = next_number
                if number >= sampler.settings.n_init and any(
                    records[j].state in (TrialState.RUNNING, TrialState.WAITING) for j in range(number - capacity + 1)
                ):
                    break  # wait for trial number - capacity so the design is schedule-independent
                trial = study.ask(distributions)  # the sampler proposes trial ``number``'s design
                if trial.number != number:
                    raise RuntimeError(f"study {study.study_name!r} is being written by another process")
                trial.set_user_attr("seed", evaluation_seed(seed, number))
                trials[number] = trial
                records[number] = _Record(space.check(trial.params), TrialState.RUNNING)
                next_number += 1
            else:
                break
            running[number] = time.monotonic()
            executor.submit(number, objective, records[number].design, evaluation_seed(seed, number))
            report()
        if not running:
            break
        wait = 1.0
        if timeout_s is not None and executor.enforces_timeout:
            wait = max(0.0, min(wait, min(running.values()) + timeout_s - time.monotonic()))
        for number, outcome in executor.poll(wait):
            running.pop(number, None)
            ended(number, outcome, _tell(study, trials.pop(number), records[number], outcome, goals))
        if timeout_s is not None and executor.enforces_timeout:
            now = time.monotonic()
            for number, started in list(running.items()):
                if now - started > timeout_s:
                    executor.abort(number)
                    running.pop(number)
                    outcome = Outcome(None, {}, f"timed out after {timeout_s:g} s", now - started)
                    ended(number, outcome, _tell(study, trials.pop(number), records[number], outcome, goals))
        report()


def _tell(study, trial, record: _Record, outcome: Outcome, goals: _Goals) -> str | None:
    """Record the outcome on the trial and tell the study; returns the trial's error (None
    when it completed)."""
    for key, value in (*outcome.info.items(), *outcome.quantities.items()):
        trial.set_user_attr(str(key), _json_safe(value))
    trial.set_user_attr("wall_s", float(outcome.wall_s))
    trial.set_user_attr("host", outcome.host)
    trial.set_user_attr("worker", outcome.worker)
    told, error = goals.told(outcome)
    if error is None:
        for constraint in goals.constraints:
            trial.set_constraint(str(constraint), -constraint.slack(outcome.quantities))
        study.tell(trial.number, told)
        record.state, record.value = TrialState.COMPLETE, goals.maximized(told)
    else:
        trial.set_user_attr("error", error)
        study.tell(trial.number, state=TrialState.FAIL)
        record.state = TrialState.FAIL
    return error


def _result(study, sampler, goals: _Goals) -> OptimizationResult:
    trials = study.get_trials(deepcopy=False)
    if goals.several:
        return OptimizationResult(None, math.nan, None, trials, study, front=tuple(study.best_trials))
    sign = goals.signs[0]
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    if not complete:
        return OptimizationResult(None, math.nan, None, trials, study)
    units = np.array([sampler.trial_unit(t) for t in complete])
    values = np.array([sign * t.value for t in complete])
    index = sampler.best_index(units, values)
    best_value = float(values[index])
    if sampler.settings.noisy and len(complete) >= 3:
        best_value = sampler.posterior_mean(units, values, index)
    return OptimizationResult(dict(complete[index].params), sign * best_value, complete[index].number, trials, study)
