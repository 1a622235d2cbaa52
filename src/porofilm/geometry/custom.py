"""Scaffolds the paper did not design: from a voxel image (micro-CT) or a closed STL mesh.

Both are sampled to a grid of SDF values at cell centres and evaluated by trilinear
interpolation (kernel code 4); the gradient is that of the interpolant. Accuracy is set by
the grid: about half a voxel for voxel images (the surface is taken midway between solid
and fluid voxel centres), exact at the nodes within two spacings of the surface for meshes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from porofilm.errors import InputError
from porofilm.geometry import kernels
from porofilm.geometry.base import Scaffold, ScaffoldKernelSpec, ScaffoldMetrics, _frozen, validate_box
from porofilm.geometry.mesh_kernels import band_distance, inside_by_ray_parity
from porofilm.geometry.stl import open_edge_count, read_stl
from porofilm.geometry.voxel_metrics import metrics_from_samples
from porofilm.validation import check_positive


def signed_distance_from_mask(solid: np.ndarray, spacing_m: float, periodic_xy: bool) -> np.ndarray:
    """Signed Euclidean distance (nx, ny, nz) in m at voxel centres from a bool mask.

    Fluid voxel: distance to the nearest solid voxel centre minus h/2; solid voxel: minus
    (distance to the nearest fluid voxel centre minus h/2). With ``periodic_xy`` the image is
    wrapped by half its width in x and y first, so distances up to half a period are exact.
    """
    solid = np.asarray(solid, dtype=bool)
    if solid.ndim != 3:
        raise InputError("solid", solid.shape, "must be a 3-D bool array (nx, ny, nz)")
    if not solid.any() or solid.all():
        raise InputError("solid", "all one phase", "must contain both solid and fluid voxels")
    h = float(spacing_m)
    pad = ((solid.shape[0] // 2,) * 2, (solid.shape[1] // 2,) * 2, (0, 0)) if periodic_xy else None
    work = np.pad(solid, pad, mode="wrap") if pad else solid
    outside = ndimage.distance_transform_edt(~work, sampling=h)
    inside = ndimage.distance_transform_edt(work, sampling=h)
    sdf = np.where(work, -(inside - 0.5 * h), outside - 0.5 * h)
    if pad:
        sdf = sdf[pad[0][0]:pad[0][0] + solid.shape[0], pad[1][0]:pad[1][0] + solid.shape[1]]
    return np.ascontiguousarray(sdf)


@dataclass(frozen=True)
class GridScaffold(Scaffold):
    """A scaffold given by SDF samples ``sdf_m`` (nx, ny, nz) at the cell centres
    origin + ((i, j, k) + 1/2) h of a box of nx h x ny h x nz h, periodic in x and y when
    ``periodic_xy``. Outside the grid in z (beyond half a cell) the point is far fluid.
    ``material_z_m`` defaults to the z range of the solid voxels.
    """

    sdf_m: np.ndarray
    voxel_size_m: float
    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    periodic_xy: bool = True
    material_z_m: tuple[float, float] | None = None
    source: str = "grid"
    box_m: tuple[float, float, float] = field(init=False)
    _spec: ScaffoldKernelSpec = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        h = check_positive("voxel_size_m", self.voxel_size_m, "m")
        sdf = _frozen(np.asarray(self.sdf_m, dtype=np.float64))
        if sdf.ndim != 3 or min(sdf.shape) < 2:
            raise InputError("sdf_m", sdf.shape, "must be a 3-D array with at least 2 samples per axis")
        origin = tuple(float(v) for v in self.origin_m)
        box = tuple(float(n * h) for n in sdf.shape)
        solid_k = np.nonzero((sdf < 0).any(axis=(0, 1)))[0]
        if self.material_z_m is None:
            if len(solid_k) == 0:
                raise InputError("sdf_m", "no solid", "must contain solid samples")
            material = (float(solid_k[0] * h), float((solid_k[-1] + 1) * h))
        else:
            material = tuple(float(v) - origin[2] for v in self.material_z_m)
        box, material = validate_box(box, material)
        object.__setattr__(self, "sdf_m", sdf)
        object.__setattr__(self, "voxel_size_m", h)
        object.__setattr__(self, "origin_m", origin)
        object.__setattr__(self, "box_m", box)
        object.__setattr__(self, "material_z_m", (material[0] + origin[2], material[1] + origin[2]))
        periodic = 1.0 if self.periodic_xy else 0.0
        spec = ScaffoldKernelSpec(
            code=kernels.CODE_GRID,
            params=_frozen(np.array([periodic, periodic])),
            grid=sdf,
            grid_origin_m=_frozen(np.asarray(origin) + 0.5 * h),
            grid_spacing_m=h,
        )
        object.__setattr__(self, "_spec", spec)

    def kernel_spec(self) -> ScaffoldKernelSpec:
        return self._spec

    def metrics(self) -> ScaffoldMetrics:
        """Voxel count, marching-cubes area and widest-path throat on the stored grid
        (see :mod:`porofilm.geometry.voxel_metrics`)."""
        z0, z1 = self.material_z_m
        return metrics_from_samples(
            self.sdf_m, self.voxel_size_m, self.box_m,
            (z0 - self.origin_m[2], z1 - self.origin_m[2]), method=f"{self.source} grid",
            area_smoothing_voxels=0.7 if self.source == "voxel" else 0.0,
        )

    def describe(self) -> dict:
        return {
            "family": self.source,
            "shape": self.sdf_m.shape,
            "voxel_size_m": self.voxel_size_m,
            "box_m": self.box_m,
            "origin_m": self.origin_m,
            "material_z_m": self.material_z_m,
            "periodic_xy": self.periodic_xy,
        }


class VoxelScaffold(GridScaffold):
    """A scaffold from a segmented voxel image (True = solid), e.g. a micro-CT scan."""

    @classmethod
    def from_array(cls, solid, voxel_size_m: float, origin_m=(0.0, 0.0, 0.0), *,
                   periodic_xy: bool = True, material_z_m=None) -> VoxelScaffold:
        """``solid`` bool (nx, ny, nz), voxel (i, j, k) centred at origin + ((i, j, k) + 1/2) h."""
        h = check_positive("voxel_size_m", voxel_size_m, "m")
        sdf = signed_distance_from_mask(solid, h, periodic_xy)
        return cls(sdf, h, tuple(origin_m), periodic_xy, material_z_m, "voxel")

    @classmethod
    def from_tiff(cls, path, voxel_size_m: float, *, threshold: float | None = None,
                  origin_m=(0.0, 0.0, 0.0), periodic_xy: bool = True) -> VoxelScaffold:
        """A TIFF stack (pages along z, rows y, columns x). Bool/0-1 images are used as they
        are; grey images are segmented solid above ``threshold`` (Otsu's when None)."""
        import tifffile

        try:
            image = np.asarray(tifffile.imread(str(path)))
        except (tifffile.TiffFileError, ValueError, OSError, EOFError) as error:
            raise InputError("path", str(path), f"must be a readable TIFF stack ({error})") from None
        if image.ndim != 3:
            raise InputError("path", str(path), "must hold a 3-D stack (pages, rows, columns)")
        volume = np.transpose(image, (2, 1, 0))
        if volume.dtype == bool or set(np.unique(volume).tolist()) <= {0, 1}:
            solid = volume.astype(bool)
        else:
            if threshold is None:
                from skimage.filters import threshold_otsu

                threshold = float(threshold_otsu(volume))
            solid = volume > threshold
        return cls.from_array(solid, voxel_size_m, origin_m, periodic_xy=periodic_xy)


class MeshScaffold(GridScaffold):
    """A scaffold from a closed triangle mesh (STL) inside the box, sampled to an SDF grid."""

    @classmethod
    def from_stl(cls, path, box_m, spacing_m: float, *, unit_m: float = 1.0,
                 material_z_m=None, periodic_xy: bool = True) -> MeshScaffold:
        """Sample the mesh in ``path`` (coordinates times ``unit_m`` give m, the box's lower
        corner at the origin) on a grid of spacing ``spacing_m`` over ``box_m``.

        Inside by ray parity (the mesh must be closed); exact distances to the triangles
        within two spacings of the surface, the voxel distance transform farther out.
        Triangles lying in the x or y box faces (caps that close a periodic piece) do not
        count as surface for the distance when ``periodic_xy``.
        """
        h = check_positive("spacing_m", spacing_m, "m")
        box, _ = validate_box(box_m, (0.0, float(box_m[2])))
        shape = tuple(int(round(b / h)) for b in box)
        if any(abs(n * h - b) > 1e-6 * b for n, b in zip(shape, box, strict=True)):
            raise InputError("spacing_m", spacing_m, "must divide every box length")
        triangles = read_stl(path) * float(unit_m)
        open_edges = open_edge_count(triangles)
        if open_edges:
            raise InputError(
                "path", str(path),
                f"must be a closed (watertight) mesh: {open_edges} edges are used by an odd number of triangles "
                "(inside and outside are undefined); close the holes or cap the box faces",
            )
        inside = inside_by_ray_parity(triangles, shape, h)
        surface = triangles
        if periodic_xy:
            surface = triangles[~_on_box_face(triangles, box)]
        band = band_distance(np.ascontiguousarray(surface), shape, h, 2.0 * h)
        sdf = signed_distance_from_mask(inside, h, periodic_xy)
        near = np.isfinite(band)
        sdf[near] = np.where(inside[near], -band[near], band[near])
        return cls(sdf, h, (0.0, 0.0, 0.0), periodic_xy, material_z_m, "mesh")


def _on_box_face(triangles: np.ndarray, box) -> np.ndarray:
    tol = 1e-6 * max(box)
    flags = np.zeros(len(triangles), dtype=bool)
    for axis in (0, 1):
        coord = triangles[:, :, axis]
        flags |= np.all(np.abs(coord) < tol, axis=1) | np.all(np.abs(coord - box[axis]) < tol, axis=1)
    return flags
