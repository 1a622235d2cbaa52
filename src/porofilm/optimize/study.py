"""The design study on Optuna: ask a design, evaluate it somewhere, tell the result.

The optimizer process is the only writer to the study. Each trial records its design (the
trial's params), its value, and as user attrs its ``seed``, ``phase`` ("sobol" or "bo"),
``wall_s``, ``host`` and ``worker`` that ran it, ``error`` when it failed, and every entry of
the objective's info (e.g. ``run_dir``).

Seeds. Trial ``k`` of a study with seed ``s`` is evaluated with the seed
``numpy.random.SeedSequence([s, k]).generate_state(1)[0]``, an integer in [0, 2^32).

Schedule. With ``c`` evaluations allowed at once, the design of trial k (past the Sobol
start) conditions on the finished trials numbered k - c and below as observations and on
trials k - c + 1 .. k - 1 as pending points, waiting, if need be, for trial k - c to finish.
A study therefore gets the same designs, seeds and values whatever the executor, the timing,
or how often it was interrupted and resumed: only ``c`` and the seed matter.

Resume. Opening an existing study continues it: finished trials are kept, trials left
RUNNING (or WAITING) by a crashed or killed process are evaluated again with their recorded
design and seed, and new trials are added until the study holds ``budget`` trials.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import optuna
from optuna.distributions import FloatDistribution, IntDistribution
from optuna.trial import FrozenTrial, TrialState

from porofilm.errors import InputError
from porofilm.evaluation import Objective
from porofilm.optimize.executors import InlineExecutor, Outcome, ProcessExecutor
from porofilm.optimize.sampler import ACQUISITIONS, BayesianSampler, SamplerSettings
from porofilm.optimize.space import DesignSpace, IntParam
from porofilm.storage import check_storage_url, opening
from porofilm.validation import check_choice, check_int_range, check_positive
from porofilm.torch_threads import torch_threads as using_torch_threads

DIRECTIONS = ("maximize", "minimize")
RELAXED_PREFIX = "relaxed_"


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
    """A trial that has just ended: its design, value (None when it failed), the evaluation's
    wall time (s) and, for a failed one, the error."""

    number: int
    design: dict[str, int | float]
    value: float | None
    wall_s: float
    error: str | None = None


@dataclass(frozen=True)
class StudyProgress:
    """Counts shown while a study runs; best_value is the best observed value so far;
    ``finished``: the trials that ended since the previous report."""

    budget: int
    complete: int
    failed: int
    running: int
    best_value: float | None
    finished: tuple[FinishedTrial, ...] = ()


@dataclass(frozen=True)
class OptimizationResult:
    """best_params/best_value: the best evaluated design (by posterior mean when noisy)."""

    best_params: dict[str, int | float] | None
    best_value: float
    best_trial: int | None
    trials: list[FrozenTrial] = field(repr=False)
    study: optuna.Study = field(repr=False)


@dataclass
class _Record:
    design: dict[str, int | float]
    unit: np.ndarray
    state: TrialState
    value: float | None = None


def _distributions(space: DesignSpace) -> dict[str, optuna.distributions.BaseDistribution]:
    return {
        p.name: IntDistribution(p.low, p.high) if isinstance(p, IntParam) else FloatDistribution(p.low, p.high)
        for p in space.params
    }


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
    acquisition: str = "logei",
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
    timeout_s: float | None = None,
    executor=None,
    study_attrs: Mapping[str, object] | None = None,
    on_progress: Callable[[StudyProgress], None] | None = None,
    torch_threads: int | None = 1,
) -> OptimizationResult:
    """Run (or resume) a study of ``budget`` trials and return the best design.

    objective: ``objective(params, seed) -> float | EvaluationResult`` (porofilm.evaluation).
    storage: None (in memory), an Optuna database URL, or ``journal:PATH``.
    workers: evaluations at once. With workers = 1 and no time limit the objective runs in
        this process; otherwise in local worker processes (the objective must be picklable),
        unless ``executor`` (e.g. a DaskExecutor) is given.
    direction: "maximize" (the paper's N_bio) or "minimize".
    noisy: the objective is stochastic; the reported best is the best posterior mean.
    timeout_s: an evaluation running longer becomes a FAIL trial.
    study_attrs: extra study user attrs ("family", "steps", "objective_kind", ...).
    torch_threads: torch threads while proposing (restored after); None leaves torch alone.
    """
    check_int_range("budget", budget, 1, 10_000_000)
    check_choice("acquisition", acquisition, ACQUISITIONS)
    check_choice("direction", direction, DIRECTIONS)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("seed", seed, "must be an integer >= 0")
    workers = check_int_range("workers", workers, 1, 4096)
    if timeout_s is not None:
        check_positive("timeout_s", timeout_s, "s")
    settings = SamplerSettings(acquisition=acquisition, n_init=n_init, xi=xi, kappa=kappa, noisy=noisy)
    sampler = BayesianSampler(space, settings, seed)
    sign = 1.0 if direction == "maximize" else -1.0

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with opening(str(storage)):
        study = optuna.create_study(
            storage=open_storage(storage),
            study_name=study_name,
            direction=direction,
            load_if_exists=True,
            sampler=optuna.samplers.RandomSampler(seed=seed),
        )
    _check_and_set_attrs(study, space, acquisition, seed, direction, study_attrs)

    if executor is None:
        executor = InlineExecutor() if workers == 1 and timeout_s is None else ProcessExecutor(workers)
    owned = executor
    try:
        with using_torch_threads(torch_threads):
            _run(study, objective, space, sampler, executor, budget, seed, sign, timeout_s, on_progress)
            return _result(study, space, sampler, sign)
    finally:
        owned.close()


def _check_and_set_attrs(study, space, acquisition, seed, direction, study_attrs) -> None:
    if study.direction.name.lower() != direction:
        raise InputError("direction", direction, f"the existing study is to {study.direction.name.lower()}")
    wanted: dict[str, object] = {"family": None, "steps": None, "objective_kind": "custom"}
    wanted.update(study_attrs or {})
    wanted.update({"acquisition": acquisition, "seed": seed, "direction": direction, "parameters": ",".join(space.names)})
    existing = study.user_attrs
    for key in ("acquisition", "seed", "family", "parameters"):
        if key in existing and existing[key] != wanted[key]:
            raise InputError(
                key, wanted[key], f"the existing study {study.study_name!r} has {key} = {existing[key]!r}; use another study name"
            )
    for key, value in wanted.items():
        if key not in existing:
            study.set_user_attr(key, _json_safe(value))


def _run(study, objective, space, sampler, executor, budget, seed, sign, timeout_s, on_progress) -> None:
    distributions = _distributions(space)
    for frozen in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        study.ask(distributions)  # a trial enqueued just before a crash: run it now
    records: dict[int, _Record] = {}
    trials: dict[int, optuna.trial.Trial] = {}
    rerun: list[int] = []
    for frozen in study.get_trials(deepcopy=False):
        design = space.check(frozen.params) if frozen.params else None
        relaxed = {k.removeprefix(RELAXED_PREFIX): v for k, v in frozen.user_attrs.items() if k.startswith(RELAXED_PREFIX)}
        unit = sampler.unit_of(design, relaxed) if design else np.full(space.dim, np.nan)
        value = sign * frozen.value if frozen.state == TrialState.COMPLETE else None
        records[frozen.number] = _Record(design, unit, frozen.state, value)
        if frozen.state == TrialState.RUNNING:
            rerun.append(frozen.number)
            trials[frozen.number] = optuna.trial.Trial(study, frozen._trial_id)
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
                best_value=sign * max(values) if values else None,
                finished=tuple(finished),
            )
        )
        finished.clear()

    def ended(number: int, outcome: Outcome) -> None:
        record = records[number]
        value = sign * record.value if record.state == TrialState.COMPLETE else None
        finished.append(FinishedTrial(number, dict(record.design or {}), value, float(outcome.wall_s), outcome.error))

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
                observed = [records[j] for j in range(number - capacity + 1) if records[j].state == TrialState.COMPLETE]
                pending = [records[j].unit for j in range(max(0, number - capacity + 1), number)]
                proposal = sampler.propose(
                    number,
                    np.array([r.unit for r in observed]).reshape(-1, space.dim),
                    np.array([r.value for r in observed]),
                    np.array(pending).reshape(-1, space.dim) if pending else None,
                )
                attrs = {"seed": evaluation_seed(seed, number), "phase": proposal.phase}
                attrs.update({RELAXED_PREFIX + k: v for k, v in sampler.relaxed_values(proposal).items()})
                study.enqueue_trial(proposal.design, user_attrs=attrs)
                trial = study.ask(distributions)
                if trial.number != number:
                    raise RuntimeError(f"study {study.study_name!r} is being written by another process")
                trials[number] = trial
                records[number] = _Record(proposal.design, proposal.unit, TrialState.RUNNING)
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
            _tell(study, trials.pop(number), records[number], outcome, sign)
            ended(number, outcome)
        if timeout_s is not None and executor.enforces_timeout:
            now = time.monotonic()
            for number, started in list(running.items()):
                if now - started > timeout_s:
                    executor.abort(number)
                    running.pop(number)
                    outcome = Outcome(None, {}, f"timed out after {timeout_s:g} s", now - started)
                    _tell(study, trials.pop(number), records[number], outcome, sign)
                    ended(number, outcome)
        report()


def _tell(study, trial, record: _Record, outcome: Outcome, sign: float) -> None:
    for key, value in outcome.info.items():
        trial.set_user_attr(str(key), _json_safe(value))
    trial.set_user_attr("wall_s", float(outcome.wall_s))
    trial.set_user_attr("host", outcome.host)
    trial.set_user_attr("worker", outcome.worker)
    if outcome.error is None:
        study.tell(trial.number, outcome.value)
        record.state, record.value = TrialState.COMPLETE, sign * outcome.value
    else:
        trial.set_user_attr("error", outcome.error)
        study.tell(trial.number, state=TrialState.FAIL)
        record.state = TrialState.FAIL


def _result(study, space, sampler: BayesianSampler, sign: float) -> OptimizationResult:
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    if not complete:
        return OptimizationResult(None, math.nan, None, trials, study)
    units = np.array(
        [
            sampler.unit_of(
                space.check(t.params),
                {k.removeprefix(RELAXED_PREFIX): v for k, v in t.user_attrs.items() if k.startswith(RELAXED_PREFIX)},
            )
            for t in complete
        ]
    )
    values = np.array([sign * t.value for t in complete])
    index = sampler.best_index(units, values)
    best_value = float(values[index])
    if sampler.settings.noisy and len(complete) >= 3:
        best_value = sampler.posterior_mean(units, values, index)
    return OptimizationResult(dict(complete[index].params), sign * best_value, complete[index].number, trials, study)
