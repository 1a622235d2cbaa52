"""Read a simulation output directory written by ``porofilm simulate``.

Layout: ``summary.json`` (n_het, n_eps, n_bio, steps, seed, wall_s, family, n_unit, d_bar,
...), ``timeseries.csv`` (one row per biology step: step, time_s, n_het, n_eps, mass_het,
mass_eps, mean_s, mean_o2, n_objective), ``zprofile.csv`` (step, z_lo_m, z_hi_m, n_het,
n_eps, n_total; 100 rows per recorded step), ``checkpoint.h5`` (its attribute ``scenario``
holds the run's scenario as JSON, lengths in m) and optional ``render_step<STEP>.png`` and
``slice_step<STEP>.png``.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from porofilm.errors import InputError

_IMAGE_PATTERN = re.compile(r"^(render|slice)_step(\d+)\.png$")


@dataclass(frozen=True)
class RunOutput:
    """One simulation's stored outputs.

    summary: the parsed summary.json.
    timeseries: column name -> array of shape (n_bio_steps,).
    zprofile: column name -> array of shape (100 * n_recorded_steps,), or None.
    images: (kind, step, path) of the renders and slice views, sorted by step.
    scenario: the run's scenario as stored in checkpoint.h5 (lengths in m), or None.
    """

    path: Path
    summary: dict
    timeseries: dict[str, np.ndarray] | None
    zprofile: dict[str, np.ndarray] | None
    images: tuple[tuple[str, int, Path], ...]
    scenario: dict | None = None

    @property
    def label(self) -> str:
        s = self.summary
        if s.get("family") and s.get("family") != "unconfined" and s.get("n_unit") is not None:
            return f"{s['family']} N={s['n_unit']} D={float(s['d_bar']):.3g} (seed {s.get('seed')})"
        return f"{s.get('family', self.path.name)} (seed {s.get('seed')})"


def _read_table(path: Path) -> dict[str, np.ndarray] | None:
    if not path.is_file():
        return None
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        names = [n.strip() for n in (reader.fieldnames or [])]
    try:
        return {name: np.array([float(row[name]) for row in rows]) for name in names}
    except (TypeError, ValueError) as error:
        raise InputError("run table", str(path), f"must hold numbers only ({error})") from None


def read_scenario(path: Path | str) -> dict | None:
    """The scenario of the run in directory ``path`` (the JSON in checkpoint.h5's attribute
    ``scenario``, lengths in m), or None when there is no readable checkpoint."""
    checkpoint = Path(path) / "checkpoint.h5"
    if not checkpoint.is_file():
        return None
    import h5py

    try:
        with h5py.File(checkpoint, "r") as handle:
            text = handle.attrs.get("scenario")
    except OSError:
        return None
    if text is None:
        return None
    try:
        scenario = json.loads(text if isinstance(text, str) else bytes(text).decode())
    except (ValueError, TypeError):
        return None
    return scenario if isinstance(scenario, dict) else None


def read_run(path: Path | str) -> RunOutput:
    """Read a run directory; summary.json is required, the rest optional."""
    path = Path(path)
    summary_path = path / "summary.json"
    if not summary_path.is_file():
        raise InputError("run", str(path), "must be a simulation output directory with summary.json")
    summary = json.loads(summary_path.read_text())
    images = []
    for item in path.iterdir():
        match = _IMAGE_PATTERN.match(item.name)
        if match:
            images.append((match.group(1), int(match.group(2)), item))
    images.sort(key=lambda entry: (entry[1], entry[0]))
    return RunOutput(path, summary, _read_table(path / "timeseries.csv"),
                     _read_table(path / "zprofile.csv"), tuple(images), read_scenario(path))


def particles_against_step(run: RunOutput) -> tuple[np.ndarray, np.ndarray]:
    """(step, total particles n_het + n_eps), each of shape (n_bio_steps,)."""
    if run.timeseries is None:
        raise InputError("run", str(run.path), "must hold timeseries.csv")
    table = run.timeseries
    return table["step"], table["n_het"] + table["n_eps"]


def recorded_profile_steps(run: RunOutput) -> np.ndarray:
    """The steps at which the z-profile was recorded, sorted."""
    if run.zprofile is None:
        return np.array([], dtype=float)
    return np.unique(run.zprofile["step"])


def z_slice_counts(run: RunOutput, step: int) -> tuple[int, np.ndarray, np.ndarray]:
    """(recorded step nearest to ``step``, slice centres in m, particle counts per slice),
    arrays of shape (n_slices,)."""
    steps = recorded_profile_steps(run)
    if steps.size == 0:
        raise InputError("run", str(run.path), "must hold zprofile.csv")
    chosen = steps[int(np.argmin(np.abs(steps - step)))]
    table = run.zprofile
    rows = table["step"] == chosen
    order = np.argsort(table["z_lo_m"][rows])
    centres = 0.5 * (table["z_lo_m"][rows] + table["z_hi_m"][rows])[order]
    return int(chosen), centres, table["n_total"][rows][order]
