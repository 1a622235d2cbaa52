"""The design study end to end: studies, sweeps, references, comparison, one report.

``reproduce`` runs what Zhai & Yeo (2023) ran, at the paper's scale or at a quick one:
membrane with EI and with UCB, lattice and spheres with EI; characterization sweeps around each
family's best design and at the paper's control values; each family's best design on new seeds;
unconfined growth with replicates; the
best membrane against unconfined growth; then ``build_report``. Every piece lives in one SQLite
study file and in run directories under ``out``, so running the same command again resumes: a
finished trial or run is read back, an interrupted one continues.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from porofilm.validation import check_choice, check_int_range, check_range


@dataclass(frozen=True)
class StudyPlan:
    """One Bayesian study of a reproduction."""

    family: str
    acquisition: str
    budget: int

    @property
    def name(self) -> str:
        return f"{self.family}-{self.acquisition}"


@dataclass(frozen=True)
class ReproductionPlan:
    """Budgets, run lengths and sweeps of one reproduction scale."""

    scale: str
    scenario: str | None
    steps: int | None
    studies: tuple[StudyPlan, ...]
    n_init: int
    unconfined_replicates: int
    optimum_replicates: int
    profile_step: int
    sweep_points: int
    control_sweeps: tuple[tuple[str, dict, tuple[str, tuple[float, ...]]], ...] = field(default=())

    def with_budget_fraction(self, fraction: float) -> ReproductionPlan:
        """The plan with every study's budget scaled by ``fraction`` in (0, 1] (rounded, and at
        least n_init + 2 so that each study has Bayesian steps); sweeps and references stay."""
        check_range("budget_fraction", fraction, 1e-6, 1.0)
        studies = tuple(
            dataclasses.replace(s, budget=max(self.n_init + 2, int(round(s.budget * fraction)))) for s in self.studies
        )
        return dataclasses.replace(self, studies=studies)


PLANS = {
    "paper": ReproductionPlan(
        scale="paper", scenario=None, steps=None,
        studies=(StudyPlan("membrane", "ei", 500), StudyPlan("membrane", "ucb", 500),
                 StudyPlan("lattice", "ei", 300), StudyPlan("spheres", "ei", 500)),
        n_init=10, unconfined_replicates=5, optimum_replicates=5, profile_step=12000, sweep_points=9,
        control_sweeps=(("membrane", {"n_unit": 15}, ("d_bar", (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9))),),
    ),
    "quick": ReproductionPlan(
        scale="quick", scenario="quick", steps=None,
        studies=(StudyPlan("membrane", "ei", 20), StudyPlan("membrane", "ucb", 20),
                 StudyPlan("lattice", "ei", 14), StudyPlan("spheres", "ei", 18)),
        n_init=8, unconfined_replicates=3, optimum_replicates=3, profile_step=12000, sweep_points=5,
        # N_unit 6 in the quick scenario's 20 um box is the paper's N_unit 15 unit cell (3.33 um)
        control_sweeps=(("membrane", {"n_unit": 6}, ("d_bar", (0.1, 0.3, 0.5, 0.7, 0.9))),),
    ),
}

Progress = Callable[[str], None]

DEFAULT_WORKERS = 2
"""Evaluations at once unless told otherwise: fixed rather than the core count, because a
Bayesian study's designs depend on how many run at once, and the same command should give
the same study on every machine."""


def _executor(workers: int, threads: int | None, dask_scheduler: str | None):
    from porofilm.optimize.executors import DaskExecutor, ProcessExecutor

    if dask_scheduler is not None:
        return DaskExecutor.connect(dask_scheduler, capacity=workers)
    return ProcessExecutor(workers, threads_per_worker=threads)


def trial_lines(study: str, say: Progress):
    """An ``on_progress`` callback of :func:`porofilm.optimize.optimize` that says one line
    per finished trial: its design, N_bio, wall time and the best so far."""

    def on_progress(state) -> None:
        for trial in state.finished:
            design = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in trial.design.items())
            result = f"N_bio {trial.value:g}" if trial.value is not None else f"failed: {trial.error}"
            best = "-" if state.best_value is None else f"{state.best_value:g}"
            say(f"{study} trial {trial.number + 1}/{state.budget} ({design}): {result} in {trial.wall_s:.1f} s; best {best}")

    return on_progress


def _sweep_values(low: float, high: float, count: int, integer: bool) -> tuple:
    import numpy as np

    values = np.linspace(low, high, count)
    if integer:
        return tuple(sorted({int(round(v)) for v in values}))
    return tuple(round(float(v), 4) for v in values)


def run_studies(plan: ReproductionPlan, out: Path, storage: str, workers: int, dask_scheduler: str | None,
                seed: int, say: Progress, threads: int | None = None) -> dict[str, object]:
    """Run (or resume) every Bayesian study of the plan; returns results by study name.
    ``threads``: kernel threads of each evaluation (default: the cores divided among the
    ``workers``)."""
    from porofilm.objective import family_objective
    from porofilm.optimize import family_space, optimize

    results = {}
    for study in plan.studies:
        say(f"study {study.name}: {study.budget} trials")
        objective = family_objective(study.family, steps=plan.steps, out_root=out / "runs", scenario=plan.scenario)
        executor = _executor(workers, threads, dask_scheduler)
        try:
            results[study.name] = optimize(
                objective, family_space(study.family), study.budget, acquisition=study.acquisition, seed=seed,
                storage=storage, workers=executor.capacity, study_name=study.name, n_init=plan.n_init,
                executor=executor, on_progress=trial_lines(study.name, say),
                study_attrs={"family": study.family, "steps": plan.steps, "objective_kind": "family",
                             "scale": plan.scale},
            )
        finally:
            close = getattr(executor, "close", None)
            if close is not None:
                close()
    return results


def run_sweeps(plan: ReproductionPlan, out: Path, storage: str, results: dict, seed: int, say: Progress,
               workers: int | None = DEFAULT_WORKERS, threads: int | None = None,
               dask_scheduler: str | None = None) -> None:
    """Characterization sweeps around each family's best design, and the paper's controls,
    ``workers`` runs at once."""
    from porofilm.analysis.characterize import characterize
    from porofilm.analysis.design_space import family_bounds
    from porofilm.objective import family_objective

    sweeps = list(plan.control_sweeps)
    seen_families = set()
    for study in plan.studies:
        if study.family in seen_families or results.get(study.name) is None:
            continue
        seen_families.add(study.family)
        best = results[study.name].best_params
        if not best:
            continue
        bounds = family_bounds(study.family)
        sweeps.append((study.family, {"d_bar": float(best["d_bar"])},
                       ("n_unit", _sweep_values(bounds.n_min, bounds.n_max, plan.sweep_points, True))))
        sweeps.append((study.family, {"n_unit": int(best["n_unit"])},
                       ("d_bar", _sweep_values(bounds.d_min, bounds.d_max, plan.sweep_points, False))))
    for family, fixed, sweep in sweeps:
        label = "-".join(f"{k}{v:g}" for k, v in fixed.items())
        name = f"characterize-{family}-{label}-{sweep[0]}"
        say(f"sweep {name}: {len(sweep[1])} designs")
        objective = family_objective(family, steps=plan.steps, out_root=out / "runs", scenario=plan.scenario)
        executor = _executor(workers, threads, dask_scheduler)
        try:
            characterize(objective, family, fixed, sweep, storage, name, seed=seed, executor=executor)
        finally:
            executor.close()


def run_optimum_replicates(plan: ReproductionPlan, out: Path, storage: str, results: dict, seed: int,
                           say: Progress, workers: int = 1, threads: int | None = None,
                           dask_scheduler: str | None = None) -> None:
    """Each family's best sampled design (the design of Table 1) run again on
    ``plan.optimum_replicates`` new seeds (a one-design characterization study,
    ``replicates-<family>``), so that Table 1 reports the optimum's mean and spread rather than
    its luckiest run."""
    import optuna

    from porofilm.analysis.characterize import characterize
    from porofilm.objective import family_objective

    if plan.optimum_replicates < 1:
        return
    best: dict[str, tuple[float, dict]] = {}
    for study in plan.studies:
        if results.get(study.name) is None:
            continue
        complete = [t for t in optuna.load_study(study_name=study.name, storage=storage).trials
                    if t.state == optuna.trial.TrialState.COMPLETE]
        if not complete:
            continue
        trial = max(complete, key=lambda t: t.value)
        if study.family not in best or trial.value > best[study.family][0]:
            best[study.family] = (trial.value, dict(trial.params))
    for family, (_, params) in best.items():
        name = f"replicates-{family}"
        say(f"{name}: N {int(params['n_unit'])}, D {float(params['d_bar']):.3f} on {plan.optimum_replicates} seeds")
        objective = family_objective(family, steps=plan.steps, out_root=out / "runs", scenario=plan.scenario)
        executor = _executor(workers, threads, dask_scheduler)
        try:
            # seeds far from the studies' own, which are hashes of the study seed and trial number
            characterize(objective, family, {"n_unit": int(params["n_unit"])}, ("d_bar", (float(params["d_bar"]),)),
                         storage, name, seed=seed + 1000, replicates=plan.optimum_replicates, executor=executor)
        finally:
            executor.close()


def run_unconfined(plan: ReproductionPlan, out: Path, seed: int, say: Progress,
                   threads: int | None = None) -> list[Path]:
    """Unconfined growth with replicate seeds, in this process (``threads``: kernel threads,
    default chosen from the particle count); returns the run directories."""
    from porofilm.run_directory import run_scenario, with_overrides
    from porofilm.scenario import load_scenario

    base = load_scenario(plan.scenario or "unconfined")
    if plan.steps is not None:
        base = dataclasses.replace(base, steps=plan.steps)
    directories = []
    for replicate in range(plan.unconfined_replicates):
        run_seed = seed + 1 + replicate
        directory = out / "runs" / f"unconfined_s{run_seed}"
        say(f"unconfined replicate {replicate + 1}/{plan.unconfined_replicates}")
        run_scenario(with_overrides(base, seed=run_seed, family="unconfined"), directory, threads=threads)
        directories.append(directory)
    return directories


def reproduce(scale: str, out: Path, *, workers: int | None = None, threads: int | None = None,
              dask_scheduler: str | None = None, seed: int = 0, budget_fraction: float = 1.0,
              say: Progress = print) -> Path:
    """Run the whole reproduction at ``scale`` ("quick" or "paper") into ``out``; returns the
    report's index.html. ``budget_fraction`` scales every study's budget (the paper's 1800
    evaluations at 1.0). Rerunning continues where an interrupted reproduction stopped; rerunning
    with a larger fraction extends the studies. ``workers``: evaluations at once (default
    :data:`DEFAULT_WORKERS`; on Dask, default the cluster's threads); ``threads``: kernel
    threads per evaluation."""
    check_choice("scale", scale, tuple(PLANS))
    workers = _check_workers(workers, dask_scheduler)
    plan = PLANS[scale].with_budget_fraction(budget_fraction)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    storage = f"sqlite:///{out / 'studies.db'}"
    results = run_studies(plan, out, storage, workers, dask_scheduler, seed, say, threads)
    run_sweeps(plan, out, storage, results, seed, say, workers, threads, dask_scheduler)
    run_optimum_replicates(plan, out, storage, results, seed, say, workers, threads, dask_scheduler)
    references = run_unconfined(plan, out, seed, say, threads)
    return write_report(plan, out, storage, references, say)


def write_report(plan: ReproductionPlan, out: Path, storage: str, references: list[Path], say: Progress) -> Path:
    """One report of every study, sweep and reference in ``out``."""
    from porofilm.analysis.report import build_report
    from porofilm.analysis.run_results import read_run
    from porofilm.analysis.trace import find_characterization_studies, find_optimization_studies, load_study

    traces = [load_study(storage, name) for name in find_optimization_studies(storage)]
    characterizations = []
    for family in sorted({t.family for t in traces}):
        characterizations += find_characterization_studies(storage, family)
    shown = []
    best_membrane = []
    membrane = [t for t in traces if t.family == "membrane" and t.size]
    if membrane:
        best = max(membrane, key=lambda t: t.objective[t.best_index()])
        run_dir = best.run_dirs[best.best_index()] if best.run_dirs else None
        if run_dir and (Path(run_dir) / "summary.json").is_file():
            shown.append(read_run(Path(run_dir)))
            design = {k: shown[0].summary.get(k) for k in ("n_unit", "d_bar")}
            best_membrane = shown[:1] + [
                run for run in _replicate_runs(characterizations, "replicates-membrane")
                if {k: run.summary.get(k) for k in design} == design
            ]
    reference_runs = [read_run(path) for path in references]
    if references:
        shown.append(reference_runs[0])
    say("writing the report")
    report_dir = out / "report"
    build_report(
        traces, report_dir, characterizations=characterizations,
        reference_runs=reference_runs, runs=shown, zprofile_step=plan.profile_step,
        comparison=(best_membrane, reference_runs) if best_membrane and reference_runs else None,
    )
    return report_dir / "index.html"


def _replicate_runs(characterizations, name: str) -> list:
    """The finished runs of the one-design characterization study ``name`` (the best design's
    replicates, :func:`run_optimum_replicates`)."""
    from porofilm.analysis.run_results import read_run

    runs = []
    for trace in characterizations:
        if trace.name == name:
            runs += [read_run(Path(d)) for d in trace.run_dirs if d and (Path(d) / "summary.json").is_file()]
    return runs


def _check_workers(workers: int | None, dask_scheduler: str | None) -> int | None:
    if dask_scheduler is not None:
        from porofilm.optimize.executors import check_scheduler_address

        check_scheduler_address(dask_scheduler)
        return None if workers is None else check_int_range("workers", workers, 1, 1 << 20)
    return check_int_range("workers", DEFAULT_WORKERS if workers is None else workers, 1, 4096)


def demo(out: Path, *, budget: int = 10, workers: int | None = None, threads: int | None = None,
         steps: int | None = None, say: Progress = print) -> Path:
    """A small membrane study on the quick scenario (SQLite storage), an unconfined reference
    and their report; returns the report's index.html. ``workers`` and ``threads`` as in
    :func:`reproduce`; ``steps``: steps per simulation (default the quick scenario's)."""
    check_int_range("budget", budget, 2, 10_000)
    if steps is not None:
        check_int_range("steps", steps, 1, 10**9)
    workers = _check_workers(workers, None)
    plan = dataclasses.replace(
        PLANS["quick"], studies=(StudyPlan("membrane", "lognei", budget),), n_init=max(2, budget // 2),
        unconfined_replicates=1, optimum_replicates=0, control_sweeps=(),
        steps=steps if steps is not None else PLANS["quick"].steps,
        profile_step=min(PLANS["quick"].profile_step, steps or PLANS["quick"].profile_step),
    )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    storage = f"sqlite:///{out / 'studies.db'}"
    run_studies(plan, out, storage, workers, None, 0, say, threads)
    references = run_unconfined(plan, out, 0, say, threads)
    return write_report(plan, out, storage, references, say)

