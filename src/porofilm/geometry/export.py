"""Export a scaffold for 3-D printing (STL) and for ParaView (VTK)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from skimage import measure

from porofilm.errors import InputError
from porofilm.geometry.base import Scaffold
from porofilm.geometry.stl import write_stl
from porofilm.validation import check_positive


def _grid_shape(scaffold: Scaffold, spacing_m: float) -> tuple[int, int, int]:
    h = check_positive("spacing_m", spacing_m, "m")
    return tuple(max(int(round(b / h)), 2) for b in scaffold.box_m)


def surface_mesh(scaffold: Scaffold, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed triangle mesh of the solid: vertices (v, 3) in m, faces (f, 3), outward normals.

    Marching cubes (scikit-image) on SDF samples at cell centres over the box; one layer of
    mirrored samples outside each box face puts the zero crossing exactly on the face, so
    solid cut by a face is closed there and the mesh is watertight.
    """
    shape = _grid_shape(scaffold, spacing_m)
    h = scaffold.box_m[0] / shape[0]
    spacing = tuple(b / n for b, n in zip(scaffold.box_m, shape, strict=True))
    sdf = _sample(scaffold, shape, spacing)
    padded = np.pad(sdf, 1, mode="edge")
    for axis in range(3):
        for index in (0, -1):
            sl = [slice(None)] * 3
            sl[axis] = index
            padded[tuple(sl)] = np.abs(padded[tuple(sl)]) + 1e-6 * h
    verts, faces, _, _ = measure.marching_cubes(padded, level=0.0, spacing=spacing)
    verts = verts - 0.5 * np.asarray(spacing)
    # scikit-image orients triangles towards increasing values: fluid side, i.e. outward
    return verts, faces


def export_stl(scaffold: Scaffold, path, spacing_m: float, *, unit_m: float = 1.0) -> Path:
    """Write the solid as a watertight binary STL; coordinates in units of ``unit_m``
    (1.0: metres; 1e-6: micrometres, common for printers). Returns the path."""
    verts, faces = surface_mesh(scaffold, spacing_m)
    write_stl(path, verts / float(unit_m), faces, name=f"porofilm {scaffold.describe()['family']}")
    return Path(path)


def export_vtk(scaffold: Scaffold, path, spacing_m: float) -> Path:
    """Write for ParaView: ``.vti`` an ImageData with point arrays "sdf_m" and "solid" at
    the cell centres; ``.vtp`` the closed surface as PolyData. Returns the path."""
    import pyvista as pv

    path = Path(path)
    if path.suffix == ".vti":
        shape = _grid_shape(scaffold, spacing_m)
        spacing = tuple(b / n for b, n in zip(scaffold.box_m, shape, strict=True))
        sdf = _sample(scaffold, shape, spacing)
        image = pv.ImageData(dimensions=shape, spacing=spacing, origin=tuple(0.5 * s for s in spacing))
        image.point_data["sdf_m"] = sdf.ravel(order="F")
        image.point_data["solid"] = (sdf < 0).ravel(order="F").astype(np.uint8)
        image.save(str(path))
    elif path.suffix == ".vtp":
        verts, faces = surface_mesh(scaffold, spacing_m)
        cells = np.column_stack([np.full(len(faces), 3), faces]).ravel()
        pv.PolyData(verts, cells).save(str(path))
    else:
        raise InputError("path", str(path), "must end in .vti (SDF image) or .vtp (surface)")
    return path


def _sample(scaffold: Scaffold, shape, spacing) -> np.ndarray:
    axes = [(np.arange(n) + 0.5) * s for n, s in zip(shape, spacing, strict=True)]
    gx, gy, gz = np.meshgrid(*axes, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    return scaffold.sdf(pts).reshape(shape)
