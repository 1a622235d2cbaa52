"""Full simulation state in one HDF5 file, written atomically, from which a run resumes exactly."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from porofilm.errors import InputError
from porofilm.sim.state import ParticleState

FORMAT_VERSION = 1


@dataclass
class Checkpoint:
    """What a resumed run needs: the step, the particles, the nutrient fields, the scenario."""

    step: int
    particles: ParticleState
    nutrient_state: dict[str, np.ndarray]
    scenario_json: str
    particle_steps: int
    wall_s: float
    threads: int = 0
    """The run's kernel thread setting: a fixed count, or 0 for the automatic choice."""


def write_checkpoint(path: Path, checkpoint: Checkpoint) -> None:
    """Write to ``path`` through a temporary file so an interruption never leaves half a file."""
    path = Path(path)
    tmp = path.with_suffix(".tmp")
    with h5py.File(tmp, "w") as handle:
        handle.attrs["format_version"] = FORMAT_VERSION
        handle.attrs["step"] = checkpoint.step
        handle.attrs["next_ident"] = checkpoint.particles.next_ident
        handle.attrs["particle_steps"] = checkpoint.particle_steps
        handle.attrs["wall_s"] = checkpoint.wall_s
        handle.attrs["threads"] = int(checkpoint.threads)
        handle.attrs["scenario"] = checkpoint.scenario_json
        particles = handle.create_group("particles")
        for name, array in checkpoint.particles.to_arrays().items():
            particles.create_dataset(name, data=array)
        nutrients = handle.create_group("nutrients")
        for name, array in checkpoint.nutrient_state.items():
            nutrients.create_dataset(name, data=np.asarray(array))
    os.replace(tmp, path)


def read_checkpoint(path: Path) -> Checkpoint:
    """Read a file written by :func:`write_checkpoint`.

    A file that is empty, truncated or not a checkpoint raises InputError (the file is left as
    it is).
    """
    try:
        with h5py.File(path, "r") as handle:
            arrays = {name: handle["particles"][name][()] for name in handle["particles"]}
            nutrient_state = {name: handle["nutrients"][name][()] for name in handle["nutrients"]}
            return Checkpoint(
                step=int(handle.attrs["step"]),
                particles=ParticleState.from_arrays(arrays, int(handle.attrs["next_ident"])),
                nutrient_state=nutrient_state,
                scenario_json=str(handle.attrs["scenario"]),
                particle_steps=int(handle.attrs["particle_steps"]),
                wall_s=float(handle.attrs["wall_s"]),
                threads=int(handle.attrs.get("threads", 0)),
            )
    except (OSError, KeyError, ValueError, TypeError) as error:
        raise InputError(
            "checkpoint", str(path),
            f"is damaged ({type(error).__name__}: {error}); it was left as it is: delete the run "
            "directory to start again, or restore the file",
        ) from None


def scenario_to_json(scenario) -> str:
    """The scenario as JSON (tuples become lists), readable by scenario_from_mapping."""
    import dataclasses

    return json.dumps(dataclasses.asdict(scenario))
