"""Running one scenario into a directory: fresh, resumed, or already finished."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

from porofilm.errors import InputError
from porofilm.families import family_names
from porofilm.scenario import Scenario
from porofilm.sim.simulation import CHECKPOINT_NAME, RunSummary, Simulation


def with_overrides(
    scenario: Scenario,
    *,
    steps: int | None = None,
    seed: int | None = None,
    family: str | None = None,
    n_unit: int | None = None,
    d_bar: float | None = None,
    scaffold_file: str | None = None,
    voxel_size_m: float | None = None,
    nutrient_mode: str | None = None,
    inoculum_count: int | None = None,
) -> Scenario:
    """The scenario with command-line choices applied (each validated like the TOML field)."""
    if family is None and (n_unit is not None or d_bar is not None):
        given = "--n-unit" if n_unit is not None else "--d-bar"
        raise InputError("family", None, f"must be given with {given}: one of {', '.join(family_names())}")
    if family is not None and scaffold_file is not None:
        raise InputError("family", family, "must not be given with --scaffold (a scaffold file replaces the family)")
    if family == "unconfined" and (n_unit is not None or d_bar is not None):
        raise InputError("family", family, "takes no --n-unit or --d-bar (it has no scaffold)")
    changes = {}
    if steps is not None:
        changes["steps"] = steps
    if seed is not None:
        changes["seed"] = seed
    if family is not None or scaffold_file is not None:
        if scaffold_file is not None:
            voxel = voxel_size_m if voxel_size_m is not None else scenario.scaffold.voxel_size_m
            changes["scaffold"] = dataclasses.replace(
                scenario.scaffold, family="file", file=scaffold_file, voxel_size_m=voxel
            )
        elif family == "unconfined":
            changes["scaffold"] = dataclasses.replace(scenario.scaffold, family="none")
        else:
            if n_unit is None or d_bar is None:
                raise InputError("n_unit", n_unit, f"--n-unit and --d-bar are required with --family {family}")
            changes["scaffold"] = dataclasses.replace(scenario.scaffold, family=family, n_unit=n_unit, d_bar=d_bar)
            if scenario.name in ("unconfined", *family_names()):
                changes["name"] = family  # a family's own box with this family's scaffold
    if nutrient_mode is not None:
        changes["nutrients"] = dataclasses.replace(scenario.nutrients, mode=nutrient_mode)
    if inoculum_count is not None:
        changes["inoculum"] = dataclasses.replace(scenario.inoculum, count=inoculum_count)
    return dataclasses.replace(scenario, **changes) if changes else scenario


def prepare(scenario: Scenario, out_dir: Path | None, threads: int | None = None) -> Simulation:
    """Validate everything (the scaffold too) before anything is written, then set up the run
    (``threads``: see :class:`porofilm.sim.simulation.Simulation`)."""
    return Simulation(scenario, out_dir=out_dir, threads=threads)


def run_scenario(
    scenario: Scenario,
    out_dir: Path,
    progress: Callable[[int, int, int], None] | None = None,
    threads: int | None = None,
) -> RunSummary:
    """Run into ``out_dir``; resume from its checkpoint when one exists; reuse a finished run.
    ``threads``: kernel threads (None: a resumed run's recorded setting, else automatic).

    A finished run (summary.json for the same scenario and step count) is read back, not run again;
    a directory holding a run of another scenario is refused.
    """
    out_dir = Path(out_dir)
    summary_path = out_dir / "summary.json"
    if summary_path.exists() and (out_dir / CHECKPOINT_NAME).exists():
        summary = json.loads(summary_path.read_text())
        if summary.get("scenario") != scenario.name or summary.get("seed") != scenario.seed:
            raise InputError(
                "out_dir", str(out_dir),
                f"holds a run of scenario {summary.get('scenario')!r} seed {summary.get('seed')}, "
                f"not {scenario.name!r} seed {scenario.seed}: use another directory",
            )
        if summary.get("steps") == scenario.steps:
            fields = {f.name for f in dataclasses.fields(RunSummary)}
            return RunSummary(**{k: v for k, v in summary.items() if k in fields})
    if (out_dir / CHECKPOINT_NAME).exists():
        simulation = Simulation.resume(out_dir, threads=threads)
    else:
        simulation = prepare(scenario, out_dir, threads=threads)
    return simulation.run(until_step=scenario.steps, progress=progress)


def scenario_of_run(out_dir: Path) -> Scenario | None:
    """The scenario a run directory simulated (from its checkpoint), or None without one."""
    from porofilm.scenario import scenario_from_json
    from porofilm.sim.checkpoint import read_checkpoint

    path = Path(out_dir) / CHECKPOINT_NAME
    return scenario_from_json(read_checkpoint(path).scenario_json) if path.is_file() else None
