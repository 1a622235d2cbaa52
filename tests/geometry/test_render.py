"""The pictures show what they should: scaffold grey, cells in their species' colours."""

from __future__ import annotations

import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest

from porofilm.geometry import make_scaffold
from porofilm.observe.render import SPECIES_COLOURS, render_scene, render_slice


def _colour_share(png, hex_colour, tol=0.08):
    image = mpimg.imread(png)[..., :3]
    rgb = np.array([int(hex_colour[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    return np.mean(np.all(np.abs(image - rgb) < tol, axis=-1))


def _offscreen_works() -> bool:
    """Try a tiny offscreen render in a child process (a missing GL library can crash VTK)."""
    probe = ("import pyvista as pv; p = pv.Plotter(off_screen=True, window_size=(32, 32)); "
             "p.add_mesh(pv.Sphere()); p.screenshot(None, return_img=True); p.close()")
    try:
        return subprocess.run([sys.executable, "-c", probe], capture_output=True, timeout=120).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def _cells(n, rng, z_top):
    pos = np.column_stack([rng.uniform(0, 50e-6, n), rng.uniform(0, 50e-6, n), rng.uniform(1e-6, z_top, n)])
    species = np.zeros(n, dtype=np.int8)
    species[n // 2:] = 1
    return pos, np.full(n, 0.6e-6), species


def test_slice_shows_solid_and_both_species(tmp_path):
    sc = make_scaffold("membrane", 4, 0.5)
    pos, rad, spc = _cells(3000, np.random.default_rng(0), 12e-6)
    png = render_slice(tmp_path / "slice.png", scaffold=sc, positions_m=pos, radii_m=rad,
                       species=spc, box_m=sc.box_m, axis="y", thickness_m=2e-6)
    image = mpimg.imread(png)[..., :3]
    grey = np.mean(np.all(np.abs(image - 0.62) < 0.03, axis=-1))
    # the membrane occupies 1/2 of the box height, minus its holes, in the plot area
    assert 0.15 < grey < 0.5
    for colour in SPECIES_COLOURS.values():
        assert _colour_share(png, colour) > 0.002


def test_slice_without_cells_or_scaffold(tmp_path):
    png = render_slice(tmp_path / "empty.png", scaffold=None, positions_m=np.zeros((0, 3)),
                       radii_m=np.zeros(0), species=np.zeros(0, np.int8), box_m=(50e-6,) * 3, axis="z")
    assert _colour_share(png, SPECIES_COLOURS[0]) < 0.01


def test_scene_renders_offscreen(tmp_path):
    pytest.importorskip("pyvista")
    if not _offscreen_works():
        pytest.skip("no offscreen OpenGL (EGL or OSMesa) on this machine")
    sc = make_scaffold("lattice", 2, 0.4)
    pos, rad, spc = _cells(2000, np.random.default_rng(1), 12e-6)
    png = render_scene(tmp_path / "scene.png", scaffold=sc, positions_m=pos, radii_m=rad,
                       species=spc, box_m=sc.box_m, title="lattice", window_size=(480, 360),
                       spacing_m=2e-6)
    image = mpimg.imread(png)[..., :3]
    assert image.shape[:2] == (360, 480)
    background = np.mean(np.all(image > 0.97, axis=-1))
    assert 0.2 < background < 0.95  # something was drawn, not everything
    # shaded spheres: count pixels whose hue is blue-ish and orange-ish
    blue = np.mean((image[..., 2] > image[..., 0] + 0.2))
    orange = np.mean((image[..., 0] > image[..., 2] + 0.2))
    assert blue > 0.005 and orange > 0.005
