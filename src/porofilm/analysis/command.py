"""``porofilm report`` and ``porofilm characterize``: typer commands (registered in cli.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from porofilm.analysis.design_space import parse_target
from porofilm.errors import InputError
from porofilm.families import DESIGN_VARIABLES, family_names, is_family
from porofilm.validation import check_choice


def parse_assignment(text: str) -> tuple[str, str]:
    """Split ``"name=value"``; the name must be a design variable."""
    name, sep, value = text.partition("=")
    if not sep or not value.strip():
        raise InputError("assignment", text, "must read NAME=VALUE with NAME one of n_unit, d_bar")
    return check_choice("design variable", name.strip(), DESIGN_VARIABLES), value.strip()


def parse_fixed(items: list[str]) -> dict[str, float]:
    """``["d_bar=0.9"]`` -> ``{"d_bar": 0.9}``."""
    fixed = {}
    for item in items:
        name, value = parse_assignment(item)
        try:
            fixed[name] = float(value)
        except ValueError:
            raise InputError(f"fix.{name}", value, "must be a number") from None
    return fixed


def parse_sweep(text: str) -> tuple[str, list[float]]:
    """``NAME=LO:HI`` (n_unit: every integer; d_bar: 9 evenly spaced values),
    ``NAME=LO:HI:COUNT`` (COUNT evenly spaced values) or ``NAME=V1,V2,...``."""
    name, spec = parse_assignment(text)
    try:
        if ":" in spec:
            parts = [float(p) for p in spec.split(":")]
            if len(parts) not in (2, 3) or parts[1] < parts[0]:
                raise ValueError
            if len(parts) == 2 and name == "n_unit":
                values = list(np.arange(int(parts[0]), int(parts[1]) + 1, dtype=float))
            else:
                count = int(parts[2]) if len(parts) == 3 else 9
                if count < 1 or (len(parts) == 3 and parts[2] != count):
                    raise ValueError
                values = list(np.linspace(parts[0], parts[1], count))
        else:
            values = [float(v) for v in spec.split(",")]
    except ValueError:
        raise InputError(f"sweep.{name}", spec, "must be LO:HI, LO:HI:COUNT or V1,V2,...") from None
    if name == "n_unit":
        if any(v != round(v) for v in values):
            raise InputError("sweep.n_unit", spec, "must give integer values")
        values = [int(round(v)) for v in values]
    return name, values


def report_command(
    out: Annotated[str, typer.Option("--out", metavar="DIR", help="Directory for index.html, stats.json and figures.")],
    storage: Annotated[str | None, typer.Option(help="Optuna storage URL, e.g. sqlite:///study.db.")] = None,
    study_name: Annotated[list[str] | None, typer.Option(
        "--study-name", help="Study to report (repeatable); default: every study in the storage.")] = None,
    trace: Annotated[list[Path] | None, typer.Option(
        help="Imported trace CSV (objective, n_unit, d_bar per row, in order); repeatable.")] = None,
    family: Annotated[str | None, typer.Option(help=f"Family of the traces: {', '.join(family_names())}.")] = None,
    acquisition: Annotated[str, typer.Option(help="Acquisition label of the traces.")] = "unknown",
    target: Annotated[str | None, typer.Option(
        help="Target region, e.g. n_unit=1:10,d_bar=0.9:1.2 (default: the family's).")] = None,
    reference_run: Annotated[list[Path] | None, typer.Option(
        "--reference-run", help="Output directory of an unconfined run (repeatable).")] = None,
    run: Annotated[list[Path] | None, typer.Option(
        "--run", help="Simulation output directory to show in figure 7 (repeatable).")] = None,
    zprofile_step: Annotated[int, typer.Option(help="Step of the z-slice counts, >= 0.")] = 12000,
    seed: Annotated[int, typer.Option(help="Seed of the GP fits.")] = 0,
) -> None:
    """Turn studies (or imported traces) into figures, tables, stats.json and index.html."""
    from porofilm.analysis.report import build_report
    from porofilm.analysis.run_results import read_run
    from porofilm.analysis.trace import (
        find_characterization_studies,
        find_optimization_studies,
        load_study,
        load_trace_csv,
    )

    from porofilm.storage import check_storage_url
    from porofilm.validation import check_int_range, check_output_dir

    out = check_output_dir("out", out)
    check_int_range("zprofile_step", zprofile_step, 0, 10**9)
    if storage is not None:
        check_storage_url(storage, must_exist=True)
    traces = []
    if trace:
        if family is None:
            raise InputError("family", None, f"must be given with --trace: one of {', '.join(family_names())}")
        traces += [load_trace_csv(path, family, acquisition=acquisition) for path in trace]
    if study_name and storage is None:
        raise InputError("storage", None, "must be given with --study-name")
    from porofilm.storage import opening

    with opening(str(storage)):
        names = list(study_name or ([] if storage is None else find_optimization_studies(storage)))
        studies = [load_study(storage, name) for name in names]
        references = [s for s in studies if s.family == "unconfined"]
        traces += [s for s in studies if s.family != "unconfined"]
        characterizations = []
        if storage is not None:
            for fam in sorted({t.family for t in traces if is_family(t.family)}):
                characterizations += find_characterization_studies(storage, fam)
    region = parse_target(target) if target else None
    reference_runs = [read_run(path) for path in reference_run or []]
    shown = [read_run(path) for path in run or []]
    if not shown:
        shown = [read_run(Path(t.run_dirs[t.best_index()])) for t in traces
                 if t.size and t.run_dirs and t.run_dirs[t.best_index()]
                 and (Path(t.run_dirs[t.best_index()]) / "summary.json").is_file()]
    stats = build_report(traces, out, target=region, characterizations=characterizations,
                         reference_runs=reference_runs, reference_traces=references, runs=shown,
                         zprofile_step=zprofile_step, seed=seed)
    typer.echo(f"wrote {Path(out) / 'index.html'} ({len(stats['figures'])} figures)")


def characterize_command(
    family: Annotated[str, typer.Option(help=f"Scaffold family: {', '.join(family_names())}.")],
    sweep: Annotated[str, typer.Option(
        help="Swept variable: n_unit=1:15, d_bar=0.1:0.9:9 or d_bar=0.1,0.3,0.5.")],
    storage: Annotated[str, typer.Option(help="Optuna storage URL, e.g. sqlite:///study.db.")],
    fix: Annotated[list[str] | None, typer.Option(help="Fixed variable, e.g. d_bar=0.9.")] = None,
    study_name: Annotated[str | None, typer.Option(help="Default: characterize-FAMILY-FIXED-SWEEP.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of replicate 0; replicate r uses seed + r.")] = 0,
    replicates: Annotated[int, typer.Option(help="Runs per design.")] = 1,
    steps: Annotated[int | None, typer.Option(help="Steps per run (default: the scenario's).")] = None,
    out_root: Annotated[str, typer.Option(metavar="DIR", help="Where the runs' output directories go.")] = "runs",
    scenario: Annotated[str | None, typer.Option(
        help="Base scenario (named or TOML) whose box and physics the runs use (default: the family's).")] = None,
    workers: Annotated[int | None, typer.Option(
        help="Runs at once, 1..4096 (default: one per available core; the results do not depend on it).")] = None,
    threads: Annotated[int | None, typer.Option(
        help="Kernel threads of each run, 1..cores (default: the cores divided among the workers).")] = None,
) -> None:
    """Simulate the objective along one design variable with the other fixed."""
    from porofilm.analysis.characterize import characterization_designs, characterize

    from porofilm.storage import check_storage_url

    from porofilm.validation import check_output_dir

    check_choice("family", family, family_names())
    check_storage_url(storage)
    out_root = check_output_dir("out_root", out_root)
    fixed = parse_fixed(list(fix or []))
    sweep_spec = parse_sweep(sweep)
    characterization_designs(family, fixed, sweep_spec)
    name = study_name or (
        f"characterize-{family}-" + "-".join(f"{k}{v:g}" for k, v in fixed.items()) + f"-{sweep_spec[0]}")
    from porofilm.objective import family_objective

    from porofilm.cpu import available_cores, usable_threads
    from porofilm.optimize.executors import ProcessExecutor
    from porofilm.validation import check_int_range

    workers = check_int_range("workers", available_cores() if workers is None else workers, 1, 4096)
    if threads is not None:
        check_int_range("threads", threads, 1, usable_threads())
    objective = family_objective(family, steps=steps, out_root=out_root, scenario=scenario)
    if workers == 1 and threads is None:
        study = characterize(objective, family, fixed, sweep_spec, storage, name, seed, replicates)
    else:
        executor = ProcessExecutor(workers, threads_per_worker=threads)
        try:
            study = characterize(objective, family, fixed, sweep_spec, storage, name, seed, replicates,
                                 executor=executor)
        finally:
            executor.close()
    typer.echo(f"stored {len(study.trials)} runs in study {name}")
