"""Geometry metrics estimated from SDF samples on a grid (any scaffold, no closed form).

solid fraction: count of solid cell centres; wetted area: marching cubes on the sampled
SDF (scikit-image), periodic in x and y; narrowest throat: the widest path from below the
material to above it, found by bisection on a clearance threshold t: the fluid nodes with
s >= t must connect the bottom node layer to the top one (x, y periodic). The throat
diameter is 2 t, good to about one grid spacing.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from skimage import measure

from porofilm.geometry.base import ScaffoldMetrics


def metrics_from_samples(
    sdf: np.ndarray,
    spacing_m: float,
    box_m,
    material_z_m,
    origin_z_m: float = 0.0,
    method: str = "voxel estimate",
    area_smoothing_voxels: float = 0.0,
) -> ScaffoldMetrics:
    """Metrics from SDF samples ``sdf`` (nx, ny, nz) at cell centres of spacing ``spacing_m``.

    The grid covers the box in x and y (periodic); ``origin_z_m`` is the z of the grid's
    lower face. Fractions refer to the material region ``material_z_m`` and the box.
    """
    h = float(spacing_m)
    lx, ly, lz = box_m
    z0, z1 = material_z_m
    solid_volume = float(np.count_nonzero(sdf < 0.0)) * h**3
    return ScaffoldMetrics(
        solid_fraction_material=solid_volume / (lx * ly * (z1 - z0)),
        solid_fraction_box=solid_volume / (lx * ly * lz),
        porosity=1.0 - solid_volume / (lx * ly * (z1 - z0)),
        wetted_area_m2=wetted_area(_smoothed(sdf, area_smoothing_voxels), h),
        throat_diameter_m=2.0 * widest_path_clearance(sdf),
        method=f"{method}, h = {h:.3g} m",
    )


def _smoothed(sdf: np.ndarray, sigma: float) -> np.ndarray:
    if sigma <= 0.0:
        return sdf
    return ndimage.gaussian_filter(sdf, sigma, mode=("wrap", "wrap", "nearest"))


def wetted_area(sdf: np.ndarray, spacing_m: float) -> float:
    """Area (m^2) of the zero level set of ``sdf`` (nx, ny, nz), periodic in x and y."""
    padded = np.pad(sdf, ((0, 1), (0, 1), (0, 0)), mode="wrap")
    padded = np.pad(padded, ((0, 0), (0, 0), (1, 1)), mode="constant", constant_values=spacing_m)
    if padded.min() >= 0.0 or padded.max() <= 0.0:
        return 0.0
    verts, faces, _, _ = measure.marching_cubes(padded, level=0.0, spacing=(spacing_m,) * 3)
    return float(measure.mesh_surface_area(verts, faces))


def widest_path_clearance(sdf: np.ndarray) -> float:
    """Largest t (m) such that nodes with sdf >= t connect the bottom layer to the top layer.

    Returns 0 when even the fluid (t -> 0+) does not connect them.
    """
    if not _connects(sdf > 0.0):
        return 0.0
    candidates = np.unique(sdf[sdf > 0.0])
    lo, hi = 0, len(candidates) - 1  # candidates[lo] connects; search the last that does
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if _connects(sdf >= candidates[mid]):
            lo = mid
        else:
            hi = mid - 1
    return float(candidates[lo])


def _connects(open_nodes: np.ndarray) -> bool:
    """Whether open nodes join z = 0 to z = nz - 1 through face neighbours, x, y periodic."""
    labels, count = ndimage.label(open_nodes)
    if count == 0:
        return False
    parent = np.arange(count + 1)

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a_face, b_face in ((labels[0], labels[-1]), (labels[:, 0], labels[:, -1])):
        both = (a_face > 0) & (b_face > 0)
        for i, j in set(zip(a_face[both].tolist(), b_face[both].tolist(), strict=True)):
            ri, rj = find(i), find(j)
            if ri != rj:
                parent[ri] = rj
    bottom = {find(i) for i in np.unique(labels[:, :, 0]) if i > 0}
    top = {find(i) for i in np.unique(labels[:, :, -1]) if i > 0}
    return bool(bottom & top)
