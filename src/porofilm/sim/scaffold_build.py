"""From a scenario's scaffold table to a scaffold object."""

from __future__ import annotations

from pathlib import Path

from porofilm.errors import InputError
from porofilm.families import family, is_family
from porofilm.scenario import Scenario


def scaffold_for(scenario: Scenario):
    """The scenario's scaffold (None for family "none").

    A registered family (:mod:`porofilm.families`) is built in the scenario's box and
    material region; a file is a boolean .npy voxel image (True = solid), a .tif/.tiff stack
    (non-zero = solid) or a closed .stl mesh (m).
    """
    spec = scenario.scaffold
    if spec.family == "none":
        return None
    if is_family(spec.family):
        return family(spec.family).build(
            spec.n_unit, spec.d_bar, box_m=scenario.box.lengths, material_z_m=scenario.regions.material_z_m
        )
    from porofilm.geometry.custom import MeshScaffold, VoxelScaffold

    path = Path(spec.file)
    if not path.exists():
        raise InputError("scaffold.file", spec.file, "must be an existing .npy, .tif/.tiff or .stl file")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        return VoxelScaffold.from_array(_read_npy(path), spec.voxel_size_m)
    try:
        if suffix in (".tif", ".tiff"):
            return VoxelScaffold.from_tiff(path, spec.voxel_size_m)
        if suffix == ".stl":
            return MeshScaffold.from_stl(path, scenario.box.lengths, spec.voxel_size_m)
    except InputError as error:
        if error.field != "path":
            raise
        raise InputError("scaffold.file", spec.file, error.allowed) from None
    raise InputError("scaffold.file", spec.file, "must end in .npy, .tif, .tiff or .stl")


def _read_npy(path: Path):
    """The boolean solid of a .npy voxel image (numbers only; no pickled objects)."""
    import numpy as np

    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as error:
        raise InputError("scaffold.file", str(path), f"must be a NumPy .npy array of numbers ({error})") from None
    if not isinstance(array, np.ndarray) or array.dtype.kind not in "biuf":
        raise InputError("scaffold.file", str(path), "must be a NumPy .npy array of booleans or numbers")
    return array.astype(bool)
