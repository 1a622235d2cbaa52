"""``porofilm report``: studies (or imported traces) and runs -> figures, tables, stats.json, index.html."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from porofilm.errors import InputError
from porofilm.families import family_names, is_family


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
    """Turn studies (or imported traces) into figures, tables, stats.json and index.html.
    A study of several objectives adds its Pareto front (the designs drawn from its runs'
    scenario), its hypervolume and the designs dominating the family's single-objective optimum."""
    from porofilm.analysis.design_space import parse_target
    from porofilm.analysis.report import build_report
    from porofilm.analysis.run_results import read_run
    from porofilm.analysis.trace import (
        find_characterization_studies,
        find_optimization_studies,
        load_study,
        load_trace_csv,
    )
    from porofilm.storage import check_storage_url, opening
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
    geometry = None
    several = [t for t in traces if t.several and t.is_family_study]
    if several:
        from porofilm.objective import family_geometry_of_runs

        geometry = family_geometry_of_runs(d for t in several for d in t.run_dirs)
    stats = build_report(traces, out, target=region, characterizations=characterizations,
                         reference_runs=reference_runs, reference_traces=references, runs=shown,
                         zprofile_step=zprofile_step, seed=seed, geometry=geometry)
    typer.echo(f"wrote {Path(out) / 'index.html'} ({len(stats['figures'])} figures)")
