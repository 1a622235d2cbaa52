"""The family SDFs are exact Euclidean distances (checked against brute force)."""

from __future__ import annotations

import numpy as np
import pytest
from indicator import is_solid
from scipy.spatial import cKDTree

from porofilm.geometry import make_scaffold

CASES = [
    ("membrane", 3, 0.5),
    ("membrane", 10, 0.1),
    ("lattice", 3, 0.3),
    ("lattice", 2, 0.5),
    ("lattice", 1, 0.5),
    ("spheres", 3, 0.8),
    ("spheres", 3, 1.1),
    ("spheres", 4, 1.2),
    ("spheres", 7, 1.1),
    ("spheres", 1, 1.2),
]


def _queries(scaffold, n, rng, band):
    """Points near the surface (|s| < band) over one unit-cell column, some outside the slab."""
    a = scaffold.a_m
    z0, z1 = scaffold.material_z_m
    pts = np.column_stack(
        [
            rng.uniform(0.0, a, 20 * n),
            rng.uniform(0.0, a, 20 * n),
            rng.uniform(z0 - 0.3 * a, z1 + 0.3 * a, 20 * n),
        ]
    )
    s = scaffold.sdf(pts)
    keep = np.abs(s) < band
    return pts[keep][:n]


@pytest.mark.parametrize(("family", "n_unit", "d_bar"), CASES)
def test_foot_point_is_on_the_surface(family, n_unit, d_bar):
    """q = p - s grad s must sit on the interface: underestimates and wrong normals fail."""
    sc = make_scaffold(family, n_unit, d_bar)
    rng = np.random.default_rng(1)
    pts = _queries(sc, 3000, rng, 0.4 * sc.a_m)
    s, g = sc.sdf_and_gradient(pts)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0, atol=1e-9)
    assert np.array_equal(is_solid(sc, pts), s < 0)
    foot = pts - s[:, None] * g
    # both phases within eps of the foot (it may sit on an edge, so probe many directions)
    eps = 1e-6 * sc.a_m
    cube = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
    cube = np.broadcast_to(cube[None] / np.sqrt(3.0), (len(pts), 27, 3))
    probes = foot[:, None, :] + eps * np.concatenate([cube, -g[:, None], g[:, None]], axis=1)
    phases = is_solid(sc, probes.reshape(-1, 3)).reshape(len(pts), -1)
    assert phases.any(axis=1).all()
    assert (~phases).any(axis=1).all()


@pytest.mark.parametrize(("family", "n_unit", "d_bar"), CASES)
def test_no_other_phase_within_distance(family, n_unit, d_bar):
    """Points on the sphere of radius |s| (1 - 1e-6) around p share p's phase: no overestimate."""
    sc = make_scaffold(family, n_unit, d_bar)
    rng = np.random.default_rng(2)
    pts = _queries(sc, 300, rng, 0.4 * sc.a_m)
    s = sc.sdf(pts)
    dirs = rng.normal(size=(400, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    for p, si in zip(pts, s, strict=True):
        shell = p + np.abs(si) * (1.0 - 1e-6) * dirs
        assert np.all(is_solid(sc, shell) == (si < 0))


@pytest.mark.parametrize(("family", "n_unit", "d_bar"), CASES[::2] + [CASES[6]])
def test_against_nearest_sample_of_the_other_phase(family, n_unit, d_bar):
    """|s| equals the distance to the nearest grid sample of the other phase within h sqrt(3)."""
    sc = make_scaffold(family, n_unit, d_bar)
    a = sc.a_m
    z0, z1 = sc.material_z_m
    h = a / 48
    xs = np.arange(-0.5 * a, 1.5 * a, h) + 0.5 * h
    zs = np.arange(z0 - 0.5 * a, z1 + 0.5 * a, h) + 0.5 * h
    gx, gy, gz = np.meshgrid(xs, xs, zs, indexing="ij")
    grid = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    solid = is_solid(sc, grid)
    rng = np.random.default_rng(3)
    pts = _queries(sc, 1500, rng, 0.45 * a)
    s = sc.sdf(pts)
    brute = np.empty_like(s)
    for phase, sel in ((True, s >= 0), (False, s < 0)):
        tree = cKDTree(grid[solid == phase])
        brute[sel] = tree.query(pts[sel])[0]
    assert np.all(np.abs(s) <= brute + 1e-12 * a)
    assert np.all(np.abs(s) >= brute - np.sqrt(3) * h)


@pytest.mark.parametrize(("family", "n_unit", "d_bar"), CASES)
def test_gradient_matches_finite_differences(family, n_unit, d_bar):
    sc = make_scaffold(family, n_unit, d_bar)
    rng = np.random.default_rng(4)
    pts = _queries(sc, 500, rng, 0.4 * sc.a_m)
    s, g = sc.sdf_and_gradient(pts)
    h = 1e-6 * sc.a_m
    fd = np.empty_like(g)
    for d in range(3):
        step = np.zeros(3)
        step[d] = h
        fd[:, d] = (sc.sdf(pts + step) - sc.sdf(pts - step)) / (2 * h)
    # away from medial ridges (where s is not differentiable) the two agree closely
    smooth = np.linalg.norm(fd, axis=1) > 1.0 - 1e-4
    assert smooth.mean() > 0.9
    assert np.allclose(fd[smooth], g[smooth], atol=1e-4)


@pytest.mark.parametrize(("family", "n_unit", "d_bar"), CASES[::3])
def test_periodic_in_x_and_y(family, n_unit, d_bar):
    sc = make_scaffold(family, n_unit, d_bar)
    rng = np.random.default_rng(5)
    lx, ly, lz = sc.box_m
    pts = rng.uniform(0.0, 1.0, (1000, 3)) * np.array([lx, ly, lz])
    shifts = [(lx, 0, 0), (0, -ly, 0), (-2 * lx, 3 * ly, 0)]
    s, g = sc.sdf_and_gradient(pts)
    for shift in shifts:
        s2, g2 = sc.sdf_and_gradient(pts + np.array(shift))
        assert np.allclose(s, s2, atol=1e-12 * lx)
        assert np.allclose(g, g2, atol=1e-6)


def test_no_repetition_in_z_outside_the_material():
    """Far above and below the material region every family is fluid at the right distance."""
    for family, d in (("membrane", 0.5), ("lattice", 0.3), ("spheres", 1.0)):
        sc = make_scaffold(family, 5, d)
        z0, z1 = sc.material_z_m
        pts = np.array([[1e-6, 2e-6, z1 + 5e-6], [3e-6, 7e-6, z0 - 4e-6]])
        s = sc.sdf(pts)
        assert np.all(s >= np.array([5e-6, 4e-6]) - 1e-15)
