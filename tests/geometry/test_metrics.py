"""Geometry metrics against closed forms and voxel counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from porofilm.geometry import make_scaffold
from porofilm.geometry.voxel_metrics import metrics_from_samples, wetted_area

H = 0.5e-6


def _voxel(sc, h=H):
    n = tuple(int(round(b / h)) for b in sc.box_m)
    return metrics_from_samples(sc.sample_grid(n, h), h, sc.box_m, sc.material_z_m)


def test_membrane_closed_forms_are_slab_minus_cylinders():
    sc = make_scaffold("membrane", 4, 0.6)
    m = sc.metrics()
    r = 0.3 * 12.5e-6
    lateral = 16 * 2 * math.pi * r * 25e-6
    faces = 2 * (50e-6**2 - 16 * math.pi * r * r)
    assert m.wetted_area_m2 == pytest.approx(lateral + faces, rel=1e-12)
    assert m.solid_fraction_material == pytest.approx(1 - math.pi * 0.6**2 / 4, rel=1e-12)
    assert m.solid_fraction_box == pytest.approx(m.solid_fraction_material / 2, rel=1e-12)
    assert m.throat_diameter_m == pytest.approx(0.6 * 12.5e-6)


def test_spheres_without_overlap_or_cut_hold_whole_balls():
    """N = 2 puts the clipping planes on cell faces: the solid is 4 whole balls."""
    sc = make_scaffold("spheres", 2, 0.9)
    m = sc.metrics()
    r = 0.45 * 25e-6
    assert m.solid_fraction_box * 50e-6**3 == pytest.approx(4 * 4 / 3 * math.pi * r**3, rel=1e-9)
    assert m.wetted_area_m2 == pytest.approx(4 * 4 * math.pi * r * r, rel=1e-9)


def test_overlapping_spheres_lose_six_caps():
    """N = 2, D = 1.1: each ball minus six caps of height R - a/2; the two caps beyond the
    clipping planes leave flat disks of radius sqrt(R^2 - a^2/4) that are wetted."""
    sc = make_scaffold("spheres", 2, 1.1)
    a = 25e-6
    r = 0.55 * a
    cap_h = r - a / 2
    volume = 4 / 3 * math.pi * r**3 - 6 * math.pi * cap_h**2 * (3 * r - cap_h) / 3
    area = 4 * math.pi * r * r - 6 * 2 * math.pi * r * cap_h + 2 * math.pi * (r * r - a * a / 4)
    m = sc.metrics()
    assert m.solid_fraction_box * 50e-6**3 == pytest.approx(4 * volume, rel=1e-9)
    assert m.wetted_area_m2 == pytest.approx(4 * area, rel=1e-9)


@pytest.mark.parametrize(
    ("family", "n_unit", "d_bar"),
    [("membrane", 3, 0.5), ("lattice", 3, 0.3), ("lattice", 1, 0.5), ("spheres", 3, 1.1),
     ("spheres", 5, 0.7)],
)
def test_closed_forms_match_voxel_counts(family, n_unit, d_bar):
    sc = make_scaffold(family, n_unit, d_bar)
    exact = sc.metrics()
    voxel = _voxel(sc)
    assert voxel.solid_fraction_box == pytest.approx(exact.solid_fraction_box, abs=3e-3)
    assert voxel.porosity == pytest.approx(exact.porosity, abs=6e-3)
    # widest-path throat on the grid: within a grid spacing or so
    assert voxel.throat_diameter_m == pytest.approx(exact.throat_diameter_m, abs=2.5 * H)


@pytest.mark.parametrize(("family", "n_unit", "d_bar"), [("membrane", 3, 0.5), ("spheres", 3, 1.1),
                                                         ("lattice", 2, 0.3)])
def test_wetted_area_matches_marching_cubes_extrapolated(family, n_unit, d_bar):
    """Marching cubes converges to the closed form (Richardson over h = 1 and 0.5 um)."""
    sc = make_scaffold(family, n_unit, d_bar)
    areas = []
    for h in (1e-6, 0.5e-6):
        n = tuple(int(round(b / h)) for b in sc.box_m)
        areas.append(wetted_area(sc.sample_grid(n, h), h))
    extrapolated = 2 * areas[1] - areas[0]
    assert extrapolated == pytest.approx(sc.metrics().wetted_area_m2, rel=0.01)


def test_throat_closed_forms_and_blocking():
    membrane = make_scaffold("membrane", 15, 0.1)
    assert membrane.metrics().throat_diameter_m == pytest.approx(0.1 * 50e-6 / 15)
    assert membrane.blocks_cell(1.0e-6)  # 0.33 um holes: the paper's N_bio = 0
    assert not make_scaffold("membrane", 15, 0.4).blocks_cell(1.0e-6)
    spheres = make_scaffold("spheres", 15, 1.2)
    a = 50e-6 / 15
    assert spheres.metrics().throat_diameter_m == pytest.approx(a * (math.sqrt(2) - 1.2))
    assert spheres.blocks_cell(1.0e-6)
    lattice = make_scaffold("lattice", 10, 0.3)
    assert lattice.metrics().throat_diameter_m == pytest.approx(0.3 * 5e-6)


@pytest.mark.parametrize("family, d_values", [("membrane", (0.1, 0.5, 0.9)), ("lattice", (0.1, 0.3, 0.5)),
                                              ("spheres", (0.5, 1.0, 1.2))])
def test_the_throat_alone_is_the_metrics_throat(family, d_values):
    for n_unit in (1, 7, 15):
        for d_bar in d_values:
            scaffold = make_scaffold(family, n_unit, d_bar)
            assert scaffold.narrowest_throat_m() == scaffold.metrics().throat_diameter_m


def test_throat_is_the_largest_sphere_that_crosses():
    """At the throat's centre the SDF equals half the throat diameter."""
    sc = make_scaffold("spheres", 6, 1.0)
    a = sc.a_m
    corner = np.array([[a, a, sc.z_mid_m]])
    assert 2 * sc.sdf(corner)[0] == pytest.approx(sc.metrics().throat_diameter_m, rel=1e-12)
    hole = make_scaffold("membrane", 6, 0.4)
    centre = np.array([[0.5 * hole.a_m, 0.5 * hole.a_m, hole.z_mid_m]])
    assert 2 * hole.sdf(centre)[0] == pytest.approx(hole.metrics().throat_diameter_m, rel=1e-12)


def test_solid_mask_is_the_sign_at_cell_centres():
    sc = make_scaffold("lattice", 4, 0.4)
    h = 1e-6
    mask = sc.solid_mask((50, 50, 50), h)
    assert mask.shape == (50, 50, 50)
    assert mask.mean() == pytest.approx(sc.metrics().solid_fraction_box, abs=0.02)
    assert not mask[:, :, :12].any() and not mask[:, :, 38:].any()


@pytest.mark.parametrize("name, n_unit, d_bar, centre", [
    ("membrane", 4, 0.6, (1.0, 0.5)),  # the wall between two holes, on the line joining their axes
    ("lattice", 4, 0.4, (1.0, 1.0)),  # a vertical strut, on its axis at a cell corner
    ("spheres", 4, 0.8, (0.5, 0.5)),  # a whole ball, at its centre
    ("spheres", 4, 1.2, (1.0, 0.5)),  # the neck where two balls meet, at its centre
])
def test_the_thinnest_feature_is_twice_the_depth_inside_it(name, n_unit, d_bar, centre):
    sc = make_scaffold(name, n_unit, d_bar)
    a = sc.box_m[0] / n_unit
    depth = -float(sc.sdf(np.array([[centre[0] * a, centre[1] * a, sc.z_mid_m]]))[0])
    assert sc.metrics().min_feature_m == pytest.approx(2.0 * depth, rel=1e-9)
