"""What every scaffold offers: the kernel record, the metrics record and the base class."""

from __future__ import annotations

import math

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from porofilm.errors import InputError
from porofilm.geometry import kernels
from porofilm.validation import check_positive


@dataclass(frozen=True)
class ScaffoldKernelSpec:
    """Plain arrays handed to :func:`porofilm.geometry.kernels.sdf_and_gradient`.

    code: kernel code (0 none, 1 membrane, 2 lattice, 3 spheres, 4 grid).
    params: float64 (p,), layout per code in :mod:`porofilm.geometry.kernels`.
    grid: float64 (nx, ny, nz) SDF samples in m (code 4), a 1x1x1 dummy otherwise.
    grid_origin_m: float64 (3,), position of sample (0, 0, 0) in m.
    grid_spacing_m: sample spacing in m.
    """

    code: int
    params: np.ndarray
    grid: np.ndarray
    grid_origin_m: np.ndarray
    grid_spacing_m: float

    @staticmethod
    def analytic(code: int, params) -> ScaffoldKernelSpec:
        """A spec for an analytic family (dummy grid)."""
        return ScaffoldKernelSpec(
            code=int(code),
            params=_frozen(np.asarray(params, dtype=np.float64)),
            grid=_frozen(np.zeros((1, 1, 1))),
            grid_origin_m=_frozen(np.zeros(3)),
            grid_spacing_m=1.0,
        )


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


NO_SCAFFOLD = ScaffoldKernelSpec.analytic(kernels.CODE_NONE, np.zeros(1))
"""Kernel record for a run without scaffold."""


@dataclass(frozen=True)
class ScaffoldMetrics:
    """Geometry measures of a scaffold, no simulation needed.

    solid_fraction_material: solid volume / material-region volume.
    solid_fraction_box: solid volume / box volume.
    porosity: 1 - solid_fraction_material.
    wetted_area_m2: area of the solid-fluid interface in the box (m^2), clipping faces included.
    throat_diameter_m: diameter of the largest sphere that can cross the material region
        from below to above (m); 0 when the pores are closed.
    method: "closed form" or how the numbers were estimated.
    min_feature_m: the thinnest solid part a printer must make (m): the wall between holes,
        a strut, a ball or the neck where two balls meet; nan where not known (voxel and mesh
        scaffolds).
    """

    solid_fraction_material: float
    solid_fraction_box: float
    porosity: float
    wetted_area_m2: float
    throat_diameter_m: float
    method: str
    min_feature_m: float = math.nan

    def as_dict(self) -> dict:
        return {
            "solid_fraction_material": self.solid_fraction_material,
            "solid_fraction_box": self.solid_fraction_box,
            "porosity": self.porosity,
            "wetted_area_m2": self.wetted_area_m2,
            "throat_diameter_m": self.throat_diameter_m,
            "min_feature_m": self.min_feature_m,
            "method": self.method,
        }


class Scaffold(ABC):
    """A porous scaffold in a box periodic in x and y, given by its signed distance.

    Subclasses are frozen dataclasses with ``box_m`` (3,) and ``material_z_m`` (2,) fields
    and implement :meth:`kernel_spec`, :meth:`metrics` and :meth:`describe`.
    """

    box_m: tuple[float, float, float]
    material_z_m: tuple[float, float]

    @abstractmethod
    def kernel_spec(self) -> ScaffoldKernelSpec:
        """The plain-array record the simulator's numba kernels read."""

    @abstractmethod
    def metrics(self) -> ScaffoldMetrics:
        """Solid fraction, porosity, wetted area and narrowest throat."""

    @abstractmethod
    def describe(self) -> dict:
        """A flat dict for summaries (family, sizes in m)."""

    def sdf_and_gradient(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (n,) in m and its gradient (n, 3) at ``points`` (n, 3) in m."""
        pts = _as_points(points)
        spec = self.kernel_spec()
        return kernels.sdf_and_gradient_many(
            spec.code, spec.params, spec.grid, spec.grid_origin_m, spec.grid_spacing_m, pts
        )

    def sdf(self, points) -> np.ndarray:
        """Signed distance (n,) in m at ``points`` (n, 3) in m: > 0 fluid, < 0 solid."""
        return self.sdf_and_gradient(points)[0]

    def sample_grid(self, shape, spacing_m: float, origin_m=(0.0, 0.0, 0.0)) -> np.ndarray:
        """SDF (nx, ny, nz) in m at the cell centres origin + ((i, j, k) + 1/2) h."""
        nx, ny, nz = (int(n) for n in shape)
        h = check_positive("spacing_m", spacing_m, "m")
        axes = [origin_m[d] + (np.arange(n) + 0.5) * h for d, n in enumerate((nx, ny, nz))]
        gx, gy, gz = np.meshgrid(*axes, indexing="ij")
        pts = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
        return self.sdf(pts).reshape(nx, ny, nz)

    def plane_solid(self, axis: str, position_m: float, resolution: int = 400) -> np.ndarray:
        """Bool (n_v, n_h): True where the plane ``axis`` = ``position_m`` (m) is solid,
        sampled at ``resolution`` cell centres along its first in-plane axis (x for the y and
        z planes, y for the x plane) and proportionally many along the second."""
        axes_of = {"x": (1, 2), "y": (0, 2), "z": (0, 1)}
        if axis not in axes_of:
            raise InputError("axis", axis, "must be one of x, y, z")
        h_axis, v_axis = axes_of[axis]
        box = self.box_m
        n_h = int(resolution)
        n_v = max(int(resolution * box[v_axis] / box[h_axis]), 2)
        gh, gv = np.meshgrid((np.arange(n_h) + 0.5) * box[h_axis] / n_h, (np.arange(n_v) + 0.5) * box[v_axis] / n_v)
        pts = np.zeros((gh.size, 3))
        pts[:, h_axis] = gh.ravel()
        pts[:, v_axis] = gv.ravel()
        pts[:, "xyz".index(axis)] = position_m
        return (self.sdf(pts) < 0).reshape(gh.shape)

    def solid_mask(self, shape, spacing_m: float) -> np.ndarray:
        """Bool (nx, ny, nz): True where the cell centre ((i+1/2) h, (j+1/2) h, (k+1/2) h) is solid."""
        return self.sample_grid(shape, spacing_m) < 0.0

    def blocks_cell(self, diameter_m: float) -> bool:
        """True if the narrowest throat is narrower than a cell of ``diameter_m`` (m)."""
        d = check_positive("diameter_m", diameter_m, "m")
        return bool(self.narrowest_throat_m() < d)

    def narrowest_throat_m(self) -> float:
        """Diameter (m) of the largest sphere that can cross the material region,
        ``metrics().throat_diameter_m``; families whose other metrics cost more give it alone."""
        return self.metrics().throat_diameter_m


def validate_box(box_m, material_z_m) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """Check a box square in x, y and a material region inside it; return them as floats."""
    if len(box_m) != 3:
        raise InputError("box_m", box_m, "must hold three lengths (x, y, z) in m")
    box = tuple(check_positive(f"box_m[{i}]", float(v), "m") for i, v in enumerate(box_m))
    if len(material_z_m) != 2:
        raise InputError("material_z_m", material_z_m, "must hold (z_bottom, z_top) in m")
    z0, z1 = (float(v) for v in material_z_m)
    if not (0.0 <= z0 < z1 <= box[2]):
        raise InputError(
            "material_z_m", material_z_m, f"must satisfy 0 <= z_bottom < z_top <= {box[2]:g} m"
        )
    return box, (z0, z1)


def _as_points(points) -> np.ndarray:
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.shape[0] == 3:
        pts = pts.reshape(1, 3)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError("points", pts.shape, "must be an (n, 3) array of positions in m")
    return pts
