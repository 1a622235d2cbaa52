"""The ``porofilm`` command line: simulate, optimize, characterize, report, reproduce, demo."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from porofilm.errors import ClusterStartError, InputError, SimulationError

app = typer.Typer(
    help="porofilm: design porous scaffolds that steer biofilm growth.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def root() -> None:
    """porofilm: design porous scaffolds that steer biofilm growth."""


@app.command()
def simulate(
    scenario: Annotated[str, typer.Option(help="named scenario or TOML file")] = "unconfined",
    family: Annotated[Optional[str], typer.Option(help="membrane | lattice | spheres | unconfined")] = None,
    n_unit: Annotated[Optional[int], typer.Option(help="unit cells per box side, 1..15")] = None,
    d_bar: Annotated[Optional[float], typer.Option(help="the family's normalized size D")] = None,
    scaffold: Annotated[Optional[Path], typer.Option(help="custom scaffold: .npy / .tif voxel image or .stl")] = None,
    voxel_size: Annotated[Optional[float], typer.Option(help="voxel size (m) of --scaffold; sampling step for .stl")] = None,
    steps: Annotated[Optional[int], typer.Option(help="number of 10 s steps")] = None,
    seed: Annotated[Optional[int], typer.Option(help="random seed")] = None,
    nutrients: Annotated[Optional[str], typer.Option(help="nufeb | steady | uniform | linear")] = None,
    inoculum: Annotated[Optional[int], typer.Option(help="number of initial cells")] = None,
    out: Annotated[Optional[Path], typer.Option(help="output directory")] = None,
    resume: Annotated[Optional[Path], typer.Option(help="continue the interrupted run in this directory")] = None,
    threads: Annotated[
        Optional[int], typer.Option(help="threads for the kernels (default: all cores; 1 per run when running several)")
    ] = None,
) -> None:
    """Run one biofilm simulation and write its outputs."""
    from porofilm.cpu import set_kernel_threads
    from porofilm.runs import prepare, with_overrides
    from porofilm.scenario import load_scenario
    from porofilm.sim.simulation import Simulation

    if threads is not None:
        set_kernel_threads(threads)

    if resume is not None:
        if not (resume / "checkpoint.h5").exists():
            raise InputError("resume", str(resume), "must be a run directory holding checkpoint.h5")
        simulation = Simulation.resume(resume)
        target = steps if steps is not None else simulation.scenario.steps
    else:
        base = load_scenario(scenario)
        chosen = with_overrides(
            base, steps=steps, seed=seed, family=family, n_unit=n_unit, d_bar=d_bar,
            scaffold_file=str(scaffold) if scaffold else None, voxel_size_m=voxel_size,
            nutrient_mode=nutrients, inoculum_count=inoculum,
        )
        out_dir = out or Path("runs") / chosen.name
        if (out_dir / "checkpoint.h5").exists():
            raise InputError("out", str(out_dir), "already holds a run: use --resume DIR or another --out")
        simulation = prepare(chosen, out_dir)
        target = chosen.steps
    summary = _run_with_progress(simulation, target)
    typer.echo(json.dumps(summary.to_dict(), indent=2))


def _run_with_progress(simulation, target: int):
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
    import time

    started = time.perf_counter()
    first_ps = simulation.particle_steps
    with Progress(*columns, disable=not sys.stderr.isatty(), transient=False) as progress:
        task = progress.add_task("run", total=target, completed=simulation.step, particles=simulation.state.count, rate=0.0)

        def update(step: int, particles: int, particle_steps: int) -> None:
            elapsed = max(time.perf_counter() - started, 1e-9)
            progress.update(task, completed=step, particles=particles, rate=(particle_steps - first_ps) / elapsed / 1e6)

        return simulation.run(until_step=target, progress=update)


@app.command()
def reproduce(
    scale: Annotated[str, typer.Option(help="quick (minutes, a scaled box) or paper (the paper's budgets and runs)")] = "quick",
    workers: Annotated[int, typer.Option(help="simulations at once")] = 1,
    dask_scheduler: Annotated[Optional[str], typer.Option(help="Dask scheduler address tcp://HOST:PORT")] = None,
    out: Annotated[Path, typer.Option(help="output directory (rerun to resume)")] = Path("reproduction"),
    budget_fraction: Annotated[
        float, typer.Option(help="share of the scale's study budgets to run, in (0, 1]; rerun with more to extend")
    ] = 1.0,
) -> None:
    """Reproduce the design study: studies, sweeps, unconfined references, then one report."""
    from porofilm.reproduce import reproduce as run_reproduction

    index = run_reproduction(
        scale, out, workers=workers, dask_scheduler=dask_scheduler, budget_fraction=budget_fraction, say=_say
    )
    typer.echo(f"report: {index}")


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="output directory (rerun to resume)")] = Path("demo"),
    budget: Annotated[int, typer.Option(help="trials of the membrane study")] = 10,
    workers: Annotated[int, typer.Option(help="simulations at once")] = 1,
) -> None:
    """A small membrane study on the quick scenario with SQLite storage, then its report."""
    from porofilm.reproduce import demo as run_demo

    index = run_demo(out, budget=budget, workers=workers, say=_say)
    typer.echo(f"report: {index}")


def _say(message: str) -> None:
    typer.echo(f"[porofilm] {message}", err=True)


def _register_commands() -> None:
    from porofilm.analysis.command import characterize_command, report_command
    from porofilm.optimize.command import optimize_command

    app.command("optimize")(optimize_command)
    app.command("report")(report_command)
    app.command("characterize")(characterize_command)


_register_commands()


def main() -> None:
    """Entry point: bad input exits with code 2, a run that blew up or a cluster that never
    started with code 1."""
    try:
        app()
    except InputError as error:
        typer.echo(f"error: {error}", err=True)
        sys.exit(2)
    except SimulationError as error:
        typer.echo(f"simulation stopped: {error}", err=True)
        sys.exit(1)
    except ClusterStartError as error:
        typer.echo(f"cluster did not start: {error}", err=True)
        sys.exit(1)


if __name__ == "__main__":
    main()
