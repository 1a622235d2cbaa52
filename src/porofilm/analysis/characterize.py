"""Characterization sweeps: the objective along one design variable with the other fixed
(Zhai & Yeo 2023, Figures 5 and 7: N_bio along N_unit at fixed D and along D at fixed N_unit).

Each run is stored as a trial of a study of its own, with study user attributes
``{"family", "objective_kind": "family", "kind": "characterization", "fixed", "sweep"}``, so
that ``porofilm report`` finds the sweeps of a family in the same storage. Replicate ``r``
(0-based) of every design runs with seed ``seed + r``: all designs share the same seeds, so
that differences along the sweep are not seed noise.
"""

from __future__ import annotations

import socket
import time
import traceback
from collections.abc import Mapping, Sequence

from porofilm.analysis.design_space import family_bounds
from porofilm.errors import InputError
from porofilm.storage import opening
from porofilm.evaluation import Objective, as_evaluation_result
from porofilm.families import DESIGN_VARIABLES, family
from porofilm.validation import check_choice, check_int_range


def characterization_designs(name: str, fixed: Mapping[str, float],
                             sweep: tuple[str, Sequence[float]]) -> list[dict]:
    """The designs of a sweep, validated: one dict {n_unit, d_bar} per sweep value."""
    sweep_name, values = sweep
    check_choice("sweep", sweep_name, DESIGN_VARIABLES)
    if set(fixed) != set(DESIGN_VARIABLES) - {sweep_name}:
        other = (set(DESIGN_VARIABLES) - {sweep_name}).pop()
        raise InputError("fixed", dict(fixed), f"must fix exactly {other} when sweeping {sweep_name}")
    if len(values) == 0:
        raise InputError("sweep values", list(values), "must hold at least one value")
    designs = []
    for value in values:
        design = {**fixed, sweep_name: value}
        n_unit, d_bar = family(name).check_design(design["n_unit"], design["d_bar"])
        designs.append({"n_unit": n_unit, "d_bar": d_bar})
    return designs


def characterize(objective: Objective, family: str, fixed: Mapping[str, float],
                 sweep: tuple[str, Sequence[float]], storage: str, study_name: str,
                 seed: int, replicates: int = 1, executor=None):
    """Run ``objective`` on every design of the sweep ``replicates`` times and store each run
    as a trial (COMPLETE with its value, or FAIL with the error). Returns the optuna study.

    ``executor``: None runs the designs one after the other in this process; an executor of
    ``porofilm.optimize.executors`` (submit / poll / capacity) runs ``capacity`` of them at
    once. Trials are stored in design order either way, and every run's seed is fixed by its
    replicate, so the study is the same whatever the executor. A run the study already holds
    as COMPLETE (same design, same seed) is not run or recorded again, so a sweep called twice,
    or resumed, holds each run once; FAIL trials are run again."""
    import optuna
    from optuna.distributions import FloatDistribution, IntDistribution

    check_int_range("replicates", replicates, 1, 10_000)
    check_int_range("seed", seed, 0, 2**63 - 1)
    designs = characterization_designs(family, fixed, sweep)
    bounds = family_bounds(family)
    distributions = {
        "n_unit": IntDistribution(int(bounds.n_min), int(bounds.n_max)),
        "d_bar": FloatDistribution(bounds.d_min, bounds.d_max),
    }
    with opening(storage):
        study = optuna.create_study(storage=storage, study_name=study_name, direction="maximize",
                                    load_if_exists=True)
    attrs = {"family": family, "objective_kind": "family", "kind": "characterization",
             "fixed": {k: float(v) for k, v in fixed.items()}, "sweep": sweep[0],
             "seed": seed, "direction": "maximize"}
    for key, value in attrs.items():
        study.set_user_attr(key, value)
    recorded = {(int(t.params["n_unit"]), float(t.params["d_bar"]), t.user_attrs.get("seed"))
                for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))}
    runs = [(design, replicate) for design in designs for replicate in range(replicates)
            if (int(design["n_unit"]), float(design["d_bar"]), seed + replicate) not in recorded]
    if executor is None:
        outcomes = (_run_here(objective, design, seed + replicate) for design, replicate in runs)
    else:
        outcomes = _run_on(executor, objective, [(design, seed + replicate) for design, replicate in runs])
    for (design, replicate), (value, user_attrs) in zip(runs, outcomes):
        user_attrs = {"seed": seed + replicate, "replicate": replicate, **user_attrs}
        state = optuna.trial.TrialState.FAIL if value is None else optuna.trial.TrialState.COMPLETE
        study.add_trial(optuna.trial.create_trial(
            params=design, distributions=distributions, value=value, state=state,
            user_attrs=user_attrs))
    return study


def _run_here(objective: Objective, design: dict, run_seed: int) -> tuple[float | None, dict]:
    """(value or None, user attributes) of one run in this process."""
    start = time.perf_counter()
    user_attrs = {"host": socket.gethostname()}
    try:
        result = as_evaluation_result(objective(dict(design), run_seed))
    except Exception as error:  # a failed run is recorded, not fatal to the sweep
        user_attrs.update(wall_s=time.perf_counter() - start, error=f"{type(error).__name__}: {error}",
                          traceback=traceback.format_exc(limit=5))
        return None, user_attrs
    user_attrs.update({k: v for k, v in result.info.items()})
    user_attrs["wall_s"] = time.perf_counter() - start
    return float(result.value), user_attrs


def _run_on(executor, objective: Objective, runs: list[tuple[dict, int]]):
    """Yield (value or None, user attributes) of each run in order, ``executor.capacity`` at once."""
    done: dict[int, tuple[float | None, dict]] = {}
    running: set[int] = set()
    submitted = 0
    for index in range(len(runs)):
        while index not in done:
            while submitted < len(runs) and len(running) < executor.capacity:
                design, run_seed = runs[submitted]
                executor.submit(submitted, objective, design, run_seed)
                running.add(submitted)
                submitted += 1
            for key, outcome in executor.poll(1.0):
                running.discard(key)
                attrs = {"host": outcome.host, "wall_s": outcome.wall_s, **dict(outcome.info)}
                if outcome.error is not None:
                    attrs["error"] = outcome.error
                done[key] = (None if outcome.error is not None else float(outcome.value), attrs)
        yield done.pop(index)
