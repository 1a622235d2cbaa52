"""``porofilm optimize``: run or resume a design study from the command line; the batch
cluster it may start from a TOML file of job options."""

from __future__ import annotations

import math
import pathlib
import shutil
import tomllib
from typing import Annotated

import typer

from porofilm.commands.options import check_threads
from porofilm.errors import ClusterStartError, InputError
from porofilm.families import family_names
from porofilm.validation import check_choice, check_int_range, check_range

CLUSTERS = ("slurm", "pbs")


def jobqueue_cluster(kind: str, config_path: pathlib.Path | None):
    """A dask-jobqueue cluster (not yet scaled) from a TOML file's ``[cluster]`` table.

    The table's keys are passed to SLURMCluster or PBSCluster (cores, memory, walltime,
    queue, account, job_extra_directives, ...); ``jobs`` (default 1) is how many batch jobs
    to request; ``start_timeout_s`` (default: none, wait as long as the queue holds the jobs)
    how long to wait for the first worker. Returns (cluster, jobs, worker processes per job,
    start timeout in s or None).
    """
    check_choice("cluster", kind, CLUSTERS)
    options: dict = {}
    if config_path is not None:
        try:
            options = dict(tomllib.loads(pathlib.Path(config_path).read_text()).get("cluster", {}))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise InputError("cluster_config", str(config_path), f"must be a readable TOML file ({exc})") from exc
    jobs = check_int_range("cluster.jobs", options.pop("jobs", 1), 1, 100_000)
    start_timeout = options.pop("start_timeout_s", None)
    if start_timeout is not None:
        start_timeout = check_range("cluster.start_timeout_s", start_timeout, 1.0, 1e7, "s")
    options.setdefault("cores", 1)
    options.setdefault("memory", "4GB")
    import dask_jobqueue

    cls = dask_jobqueue.SLURMCluster if kind == "slurm" else dask_jobqueue.PBSCluster
    # a job that cannot be submitted is only logged by dask-jobqueue, and the study would then
    # wait for workers forever: refuse up front where the batch commands are missing
    missing = [c for c in (cls.job_cls.submit_command, cls.job_cls.cancel_command) if shutil.which(c) is None]
    if missing:
        raise InputError("cluster", kind, f"needs {' and '.join(missing)} on PATH (run it on the cluster's login node)")
    return cls(**options), jobs, int(options.get("processes", 1)), start_timeout


def _wait_for_a_worker(client, cluster, timeout_s: float) -> None:
    """Return once a worker has joined; else close the cluster (cancelling its jobs) and raise
    ClusterStartError: a job that cannot be submitted or never starts would otherwise leave
    the study waiting for ever, since dask-jobqueue only logs a failed submission."""
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        client.close()
        try:
            cluster.close()
        except AssertionError:  # distributed asserts against jobs whose submission failed
            pass
        raise ClusterStartError(
            f"no Dask worker joined within cluster.start_timeout_s = {timeout_s:g} s: check that the "
            "batch jobs were submitted and started (the scheduler's queue, the job logs)"
        ) from None


def optimize_command(
    family: Annotated[str | None, typer.Option(help=f"Scaffold family: {', '.join(family_names())}.")] = None,
    objective: Annotated[
        str | None, typer.Option(help="Built-in benchmark objective instead of a family: branin, hartmann6, branin-mi, "
                                      "hartmann6-noisy, or branin-currin (two objectives: branin, currin).")
    ] = None,
    acquisition: Annotated[str | None, typer.Option(
        help="lognei (default for a family or a noisy objective), logei (default for a deterministic one), "
             "ei, ucb, paper-ei or paper-ucb; qlognehvi with --objectives.")] = None,
    objectives: Annotated[str | None, typer.Option(
        help="Several objectives, comma-separated, each optionally prefixed max: or min: (e.g. n_bio,solid_fraction). "
             "Family studies: run observables n_bio, n_het, n_eps (maximized unless told) and geometry "
             "solid_fraction, solid_fraction_box (minimized), porosity, wetted_area_m2, throat_diameter_m, "
             "min_feature_m (maximized).")] = None,
    constraint: Annotated[list[str] | None, typer.Option(
        help='A bound "NAME OP NUMBER" (OP <=, >=, <, >) on a quantity, e.g. "min_feature_m >= 1e-6"; repeat for more. '
             "Geometry bounds are never violated by a proposal; run observables are modelled (with --objectives).")] = None,
    reference_point: Annotated[str | None, typer.Option(
        help="With --objectives: the worst value of each objective still worth anything, comma-separated "
             "(default: inferred from the observed front).")] = None,
    budget: Annotated[int, typer.Option(help="Trials in the study (resuming counts those already there).")] = 40,
    workers: Annotated[int | None, typer.Option(help="Evaluations at once (default 1; on Dask, the cluster's threads).")] = None,
    dask_scheduler: Annotated[str | None, typer.Option(help="Dask scheduler address, tcp://HOST:PORT.")] = None,
    cluster: Annotated[str | None, typer.Option(help="Start a dask-jobqueue cluster: slurm or pbs.")] = None,
    cluster_config: Annotated[pathlib.Path | None, typer.Option(help="TOML file with a \\[cluster] table of job options (dask-jobqueue keywords, jobs, start_timeout_s).")] = None,
    storage: Annotated[str | None, typer.Option(help="Optuna storage URL (default sqlite:///OUT/STUDY.db; journal:PATH for a journal file).")] = None,
    study_name: Annotated[str | None, typer.Option(help="Study name (default FAMILY-ACQUISITION-seedK).")] = None,
    steps: Annotated[int | None, typer.Option(help="Simulation steps per evaluation (family studies; default the scenario's).")] = None,
    seed: Annotated[int, typer.Option(help="Study seed: fixes the Sobol start and every evaluation's seed.")] = 0,
    out: Annotated[str, typer.Option(metavar="DIR", help="Folder for the study database and run directories.")] = "studies",
    n_init: Annotated[int, typer.Option(help="Scrambled Sobol initial designs.")] = 10,
    output_warping: Annotated[str | None, typer.Option(
        help="Warping of the values the GP fits: none, power or copula (default: porofilm's, docs/optimize.md; "
             "none for paper-ei and paper-ucb).")] = None,
    timeout: Annotated[float | None, typer.Option(help="Seconds an evaluation may run before it becomes a FAIL trial.")] = None,
    quiet: Annotated[bool, typer.Option(help="No progress display.")] = False,
    scenario: Annotated[str | None, typer.Option(
        help="Base scenario (named or TOML) of family studies (default: the family's, the paper's box).")] = None,
    threads: Annotated[int | None, typer.Option(
        help="Kernel threads of each evaluation, 1..cores (default: the cores divided among the workers; 1 on Dask).")] = None,
):
    """Run or resume a Bayesian design study; run the same command again to resume it."""
    from porofilm.optimize.executors import check_scheduler_address
    from porofilm.optimize.sampler import ACQUISITIONS
    from porofilm.optimize.benchmark_problems import ALL_BENCHMARKS
    from porofilm.outputs import removed_if_failed_and_empty
    from porofilm.storage import check_storage_url
    from porofilm.validation import check_output_dir

    if (family is None) == (objective is None):
        raise InputError("family/objective", (family, objective), "give exactly one of --family or --objective")
    if family is not None:
        check_choice("family", family, family_names())
    else:
        check_choice("objective", objective, ALL_BENCHMARKS)
    goals = study_goals(family, objective, objectives, constraint or [], reference_point)
    if acquisition is not None:
        check_choice("acquisition", acquisition, ("qlognehvi",) if goals["objectives"] else ACQUISITIONS)
    check_int_range("budget", budget, 1, 10_000_000)
    if workers is not None:
        check_int_range("workers", workers, 1, 4096)
    if seed < 0:
        raise InputError("seed", seed, "must be an integer >= 0")
    if steps is not None:
        check_int_range("steps", steps, 1, 10**9)
    if cluster is not None:
        check_choice("cluster", cluster, CLUSTERS)
        if dask_scheduler is not None:
            raise InputError("cluster", cluster, "give either --cluster or --dask-scheduler, not both")
    out = check_output_dir("out", out)
    if threads is not None:
        check_threads(threads)
    if storage is not None:
        check_storage_url(storage)
    if dask_scheduler is not None:
        check_scheduler_address(dask_scheduler)
    with removed_if_failed_and_empty(out, out / "runs"):
        return _run_study(
            family, objective, acquisition, budget, workers, dask_scheduler, cluster, cluster_config, storage,
            study_name, steps, seed, out, n_init, timeout, quiet, scenario, threads, goals, output_warping,
        )


def study_goals(family: str | None, benchmark: str | None, objectives: str | None, constraints: list[str],
                reference_point: str | None) -> dict:
    """The goals typed on the command line, checked against what the study's objective
    reports: {"objectives": name -> direction (empty: one objective), "constraints": tuple of
    Constraint, "reference_point": tuple of floats or None}."""
    from porofilm.optimize.benchmark_problems import SEVERAL_OBJECTIVES
    from porofilm.optimize.constraints import check_quantity_names, parse_constraint, parse_objectives

    if family is not None:
        from porofilm.objective import QUANTITIES

        defaults = {name: q.direction for name, q in QUANTITIES.items()}
    else:
        defaults = {name: "minimize" for name in SEVERAL_OBJECTIVES.get(benchmark, ())}
    goals: dict = {"objectives": {}, "constraints": (), "reference_point": None}
    if objectives is not None:
        if not defaults:
            raise InputError("objectives", objectives, f"needs a family or a benchmark of several objectives "
                                                       f"({', '.join(SEVERAL_OBJECTIVES)})")
        goals["objectives"] = parse_objectives(objectives, defaults)
    goals["constraints"] = check_quantity_names(tuple(parse_constraint(text) for text in constraints), tuple(defaults))
    if reference_point is not None:
        if not goals["objectives"]:
            raise InputError("reference_point", reference_point, "needs --objectives")
        try:
            point = tuple(float(v) for v in reference_point.split(","))
        except ValueError:
            point = ()
        if len(point) != len(goals["objectives"]) or not all(math.isfinite(v) for v in point):
            raise InputError("reference_point", reference_point,
                             f"must be {len(goals['objectives'])} finite numbers separated by commas, one per objective")
        goals["reference_point"] = point
    return goals


def _run_study(family, objective, acquisition, budget, workers, dask_scheduler, cluster, cluster_config, storage,
               study_name, steps, seed, out, n_init, timeout, quiet, scenario, threads, goals, output_warping):
    from porofilm.optimize.executors import DaskExecutor, ProcessExecutor
    from porofilm.optimize.space import family_space
    from porofilm.optimize.study import optimize
    from porofilm.optimize.sampler import default_acquisition
    from porofilm.optimize.benchmark_problems import BenchmarkObjective, objective_space

    if family is not None:
        from porofilm.objective import family_objective

        space = family_space(family)
        fn = family_objective(family, steps=steps, out_root=out / "runs", scenario=scenario)
        direction, kind, label, noisy = "maximize", "family", family, True
    else:
        space = objective_space(objective)
        fn = BenchmarkObjective(objective)
        direction, kind, label, noisy = "minimize", "test", objective, fn.noisy
    several = goals["objectives"] or None
    method = "-".join(several) if several else acquisition or default_acquisition(noisy)
    name = study_name or f"{label}-{method}-seed{seed}"
    if storage is None:
        out.mkdir(parents=True, exist_ok=True)
        storage = f"sqlite:///{out / name}.db"

    executor = None
    jq_cluster = None
    if dask_scheduler is not None:
        executor = DaskExecutor.connect(dask_scheduler, capacity=workers)
        if threads is not None:
            executor.kernel_threads = threads
    elif cluster is not None:
        from distributed import Client

        jq_cluster, jobs, per_job, start_timeout = jobqueue_cluster(cluster, cluster_config)
        jq_cluster.scale(jobs=jobs)
        client = Client(jq_cluster)
        if start_timeout is not None:
            _wait_for_a_worker(client, jq_cluster, start_timeout)
        executor = DaskExecutor(client, capacity=workers or jobs * per_job, owns_client=True,
                                kernel_threads=threads or 1)
    elif workers is not None and workers > 1 or family is not None or timeout is not None:
        executor = ProcessExecutor(workers or 1, threads_per_worker=threads)

    progress, on_progress = _progress_display(quiet, name)
    try:
        with progress:
            result = optimize(
                fn,
                space,
                budget,
                acquisition=acquisition,
                seed=seed,
                storage=storage,
                workers=executor.capacity if executor is not None else 1,
                study_name=name,
                direction=direction,
                n_init=n_init,
                noisy=noisy,
                output_warping=output_warping,
                timeout_s=timeout,
                executor=executor,
                study_attrs={"family": label, "steps": steps, "objective_kind": kind},
                on_progress=on_progress,
                objectives=several,
                constraints=goals["constraints"],
                reference_point=goals["reference_point"],
            )
    finally:
        if jq_cluster is not None:
            jq_cluster.close()
    if not quiet and several:
        typer.echo(f"study {name!r} in {storage}: {len(result.front)} designs on the front "
                   f"(trials {', '.join(str(t.number) for t in result.front)})")
    elif not quiet:
        typer.echo(f"study {name!r} in {storage}: best {result.best_value:.6g} at {result.best_params} (trial {result.best_trial})")
    return result


def _progress_display(quiet: bool, name: str):
    from contextlib import contextmanager, nullcontext

    if quiet:
        return nullcontext(), None
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[best]}  running {task.fields[running]}  failed {task.fields[failed]}"),
        TimeElapsedColumn(),
    )
    task = progress.add_task(name, total=None, best="best -", running=0, failed=0)
    shown = []

    @contextmanager
    def display():
        # drawn from the study's first report on, once its storage and settings were accepted
        try:
            yield
        finally:
            if shown:
                progress.stop()

    def on_progress(state) -> None:
        if not shown:
            progress.start()
            shown.append(True)
        best = "best -" if state.best_value is None else f"best {state.best_value:.6g}"
        if state.front_size is not None:
            best = f"front of {state.front_size}"
        progress.update(
            task,
            total=state.budget,
            completed=state.complete + state.failed,
            best=best,
            running=state.running,
            failed=state.failed,
        )

    return display(), on_progress
