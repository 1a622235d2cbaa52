"""``porofilm simulate``: one simulation from a scenario, a design or a scaffold file; or a resume."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from porofilm.commands.options import THREADS_HELP, check_threads, say
from porofilm.errors import InputError
from porofilm.families import d_bar_help, family_names, n_unit_help


def _named_scenarios() -> str:
    # read here rather than from porofilm.scenario, which would load numba for --help
    from importlib import resources

    folder = resources.files("porofilm") / "scenarios"
    return ", ".join(sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml")))


def simulate_command(
    scenario: Annotated[str, typer.Option(help=f"named scenario ({_named_scenarios()}) or a TOML file")] = "unconfined",
    family: Annotated[Optional[str], typer.Option(help=f"{' | '.join(family_names())} | unconfined")] = None,
    n_unit: Annotated[Optional[int], typer.Option(help=n_unit_help() + " (with --family)")] = None,
    d_bar: Annotated[Optional[float], typer.Option(help=d_bar_help() + " (with --family)")] = None,
    scaffold: Annotated[Optional[Path], typer.Option(help="custom scaffold: .npy / .tif voxel image or .stl")] = None,
    voxel_size: Annotated[Optional[float], typer.Option(help="voxel size (m) of --scaffold; sampling step for .stl")] = None,
    steps: Annotated[Optional[int], typer.Option(help="number of 10 s steps, >= 1")] = None,
    seed: Annotated[Optional[int], typer.Option(help="random seed")] = None,
    nutrients: Annotated[Optional[str], typer.Option(help="nufeb | steady | uniform | linear")] = None,
    inoculum: Annotated[Optional[int], typer.Option(help="number of initial cells")] = None,
    out: Annotated[Optional[str], typer.Option(metavar="DIR", help="output directory (default runs/SCENARIO)")] = None,
    resume: Annotated[Optional[Path], typer.Option(help="continue the interrupted run in this directory")] = None,
    threads: Annotated[Optional[int], typer.Option(help=THREADS_HELP)] = None,
) -> None:
    """Run one biofilm simulation and write its outputs."""
    from porofilm.run_directory import with_overrides
    from porofilm.scenario import load_scenario
    from porofilm.sim.simulation import Simulation
    from porofilm.validation import check_int_range, check_output_dir

    if threads is not None:
        check_threads(threads)
    if steps is not None:
        check_int_range("steps", steps, 1, 10**9)
    if resume is not None:
        if not (resume / "checkpoint.h5").exists():
            raise InputError("resume", str(resume), "must be a run directory holding checkpoint.h5")
        simulation = Simulation.resume(resume, threads=threads)
        target = steps if steps is not None else simulation.scenario.steps
        if target < simulation.step:
            raise InputError("steps", target, f"must be >= {simulation.step}, the step the run has reached")
    else:
        base = load_scenario(scenario)
        chosen = with_overrides(
            base, steps=steps, seed=seed, family=family, n_unit=n_unit, d_bar=d_bar,
            scaffold_file=str(scaffold) if scaffold else None, voxel_size_m=voxel_size,
            nutrient_mode=nutrients, inoculum_count=inoculum,
        )
        out_dir = check_output_dir("out", out if out is not None else Path("runs") / chosen.name)
        if (out_dir / "checkpoint.h5").exists():
            raise InputError("out", str(out_dir), "already holds a run: use --resume DIR or another --out")
        simulation = Simulation(chosen, out_dir=out_dir, threads=threads)
        target = chosen.steps
    summary = _run_with_progress(simulation, target)
    typer.echo(json.dumps(summary.to_dict(), indent=2))


def _run_with_progress(simulation, target: int):
    """Run to ``target`` with a progress bar on a terminal, a line per tenth of the run otherwise."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = (
        TextColumn("step {task.completed:>6.0f}/{task.total:.0f}"),
        BarColumn(),
        TextColumn("{task.fields[particles]:>8} particles"),
        TextColumn("{task.fields[rate]:>6.2f} M particle-steps/s"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    started = time.perf_counter()
    first_ps = simulation.particle_steps
    first_step = simulation.step
    bar = sys.stderr.isatty()
    lines = []
    with Progress(*columns, disable=not bar, transient=False) as progress:
        task = progress.add_task("run", total=target, completed=simulation.step, particles=simulation.state.count, rate=0.0)

        def update(step: int, particles: int, particle_steps: int) -> None:
            elapsed = max(time.perf_counter() - started, 1e-9)
            rate = (particle_steps - first_ps) / elapsed / 1e6
            progress.update(task, completed=step, particles=particles, rate=rate)
            tenth = (10 * (step - first_step)) // max(target - first_step, 1)
            if not bar and tenth > len(lines):  # a log file gets a line per tenth of the run
                lines.append(step)
                say(f"step {step}/{target}: {particles} particles, {rate:.2f} M particle-steps/s, {elapsed:.1f} s")

        return simulation.run(until_step=target, progress=update)
