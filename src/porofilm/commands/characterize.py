"""``porofilm characterize``: the objective along one design variable with the other fixed."""

from __future__ import annotations

from typing import Annotated

import numpy as np
import typer

from porofilm.commands.options import check_threads
from porofilm.errors import InputError
from porofilm.families import DESIGN_VARIABLES, family_names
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
    from porofilm.cpu import available_cores
    from porofilm.objective import family_objective
    from porofilm.optimize.executors import ProcessExecutor
    from porofilm.storage import check_storage_url
    from porofilm.validation import check_int_range, check_output_dir

    check_choice("family", family, family_names())
    check_storage_url(storage)
    out_root = check_output_dir("out_root", out_root)
    fixed = parse_fixed(list(fix or []))
    sweep_spec = parse_sweep(sweep)
    characterization_designs(family, fixed, sweep_spec)
    name = study_name or (
        f"characterize-{family}-" + "-".join(f"{k}{v:g}" for k, v in fixed.items()) + f"-{sweep_spec[0]}")
    workers = check_int_range("workers", available_cores() if workers is None else workers, 1, 4096)
    if threads is not None:
        check_threads(threads)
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
