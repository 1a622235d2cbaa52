"""Voxel images and STL meshes as scaffolds; export round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from porofilm.errors import InputError
from porofilm.geometry import make_scaffold
from porofilm.geometry.custom import MeshScaffold, VoxelScaffold
from porofilm.geometry.export import export_stl, export_vtk, surface_mesh
from porofilm.geometry.stl import read_stl


def _ball_image(n, h, centre, radius):
    c = (np.arange(n) + 0.5) * h
    gx, gy, gz = np.meshgrid(c, c, c, indexing="ij")
    d = np.sqrt((gx - centre[0]) ** 2 + (gy - centre[1]) ** 2 + (gz - centre[2]) ** 2)
    return d < radius, d - radius


def test_voxel_ball_matches_the_analytic_sphere():
    h = 0.5e-6
    centre = np.array([10.2e-6, 9.7e-6, 10.1e-6])
    radius = 6.3e-6
    solid, _ = _ball_image(40, h, centre, radius)
    sc = VoxelScaffold.from_array(solid, h)
    rng = np.random.default_rng(0)
    pts = centre + rng.uniform(-9e-6, 9e-6, (5000, 3))
    exact = np.linalg.norm(pts - centre, axis=1) - radius
    s, g = sc.sdf_and_gradient(pts)
    assert np.abs(s - exact).max() < 0.75 * h  # staircase of the voxel surface
    near = np.abs(exact) < 3e-6
    radial = (pts - centre) / np.linalg.norm(pts - centre, axis=1)[:, None]
    cosine = np.sum(g[near] * radial[near], axis=1) / np.linalg.norm(g[near], axis=1)
    assert np.median(cosine) > 0.99
    m = sc.metrics()
    assert m.solid_fraction_box * 20e-6**3 == pytest.approx(4 / 3 * math.pi * radius**3, rel=0.02)
    assert m.wetted_area_m2 == pytest.approx(4 * math.pi * radius**2, rel=0.02)


def test_voxel_grid_is_periodic_in_x_and_y():
    h = 1e-6
    solid = np.zeros((20, 20, 20), dtype=bool)
    solid[:3, :, 8:12] = True  # a wall touching the x = 0 face
    sc = VoxelScaffold.from_array(solid, h)
    # just below x = L the nearest solid is across the periodic boundary
    s = sc.sdf(np.array([[19.5e-6, 10e-6, 10e-6], [-0.5e-6 + 20e-6 * 3, 10e-6, 10e-6]]))
    assert s[0] == pytest.approx(0.5e-6, abs=1e-12)
    assert s[1] == pytest.approx(0.5e-6, abs=1e-12)


def test_voxel_throat_of_a_plate_with_one_hole():
    """A solid plate with a square hole of w voxels: the widest path is the hole's inscribed circle."""
    h = 0.5e-6
    solid = np.zeros((40, 40, 40), dtype=bool)
    solid[:, :, 15:25] = True
    solid[14:26, 14:26, 15:25] = False  # 12 voxels = 6 um wide
    sc = VoxelScaffold.from_array(solid, h)
    m = sc.metrics()
    assert m.throat_diameter_m == pytest.approx(6e-6, abs=2 * h)
    assert sc.blocks_cell(7e-6) and not sc.blocks_cell(4e-6)
    solid[14:26, 14:26, 20] = True  # close the hole
    assert VoxelScaffold.from_array(solid, h).metrics().throat_diameter_m == 0.0


def test_tiff_stack_reads_pages_as_z(tmp_path):
    import tifffile

    solid = np.zeros((16, 12, 10), dtype=bool)
    solid[2:5, 3:9, 4:6] = True
    grey = np.where(solid, 200, 30).astype(np.uint8)
    path = tmp_path / "scan.tif"
    tifffile.imwrite(path, np.transpose(grey, (2, 1, 0)))
    sc = VoxelScaffold.from_tiff(path, 1e-6, periodic_xy=False)
    assert sc.sdf_m.shape == (16, 12, 10)
    assert np.array_equal(sc.solid_mask((16, 12, 10), 1e-6), solid)


def test_voxel_input_validation():
    with pytest.raises(InputError, match="both solid and fluid"):
        VoxelScaffold.from_array(np.zeros((4, 4, 4), dtype=bool), 1e-6)
    with pytest.raises(InputError, match="voxel_size_m"):
        VoxelScaffold.from_array(np.ones((4, 4, 4), dtype=bool), -1.0)


def test_stl_is_watertight_and_round_trips_the_sphere_packing(tmp_path):
    sc = make_scaffold("spheres", 3, 1.1)
    h = 0.5e-6
    verts, faces = surface_mesh(sc, h)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge shared by exactly two triangles: closed
    path = export_stl(sc, tmp_path / "spheres.stl", h)
    triangles = read_stl(path)
    assert triangles.shape == (len(faces), 3, 3)
    # enclosed volume (divergence theorem) equals the solid volume
    volume = np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6
    assert volume == pytest.approx(sc.metrics().solid_fraction_box * 50e-6**3, rel=0.01)
    back = MeshScaffold.from_stl(path, sc.box_m, h)
    rng = np.random.default_rng(1)
    pts = rng.uniform(0.0, 50e-6, (20000, 3))
    s_exact = sc.sdf(pts)
    s_back = back.sdf(pts)
    near = np.abs(s_exact) < 1e-6
    assert np.percentile(np.abs(s_back - s_exact)[near], 99) < 0.5 * h
    assert np.abs(s_back - s_exact).max() < 2 * h
    assert np.mean((s_back < 0) == (s_exact < 0)) > 0.995


def test_vtk_exports(tmp_path):
    import pyvista as pv

    sc = make_scaffold("lattice", 2, 0.4)
    image = pv.read(export_vtk(sc, tmp_path / "lattice.vti", 1e-6))
    assert image.dimensions == (50, 50, 50)
    sdf = np.asarray(image.point_data["sdf_m"])
    pts = np.asarray(image.points)
    assert np.allclose(sdf, sc.sdf(pts), atol=1e-15)
    surface = pv.read(export_vtk(sc, tmp_path / "lattice.vtp", 1e-6))
    assert surface.n_cells > 0
    verts = np.asarray(surface.points)
    inner = np.all((verts[:, :2] > 1e-6) & (verts[:, :2] < 49e-6), axis=1)  # off the cap faces
    assert np.abs(sc.sdf(verts[inner])).max() < 0.5e-6
    with pytest.raises(InputError):
        export_vtk(sc, tmp_path / "lattice.obj", 1e-6)
