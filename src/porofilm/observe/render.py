"""Pictures of a scaffold with its biofilm: a 3-D view (pyvista, offscreen) and a slice.

Both take plain arrays: positions (n, 3) m, radii (n,) m, species (n,) int8 with
0 = HET and 1 = EPS, the box (3,) m. Axes are labelled in micrometres.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from porofilm.errors import InputError

SPECIES_COLOURS = {0: "#2a7fd4", 1: "#e8a33d"}
SPECIES_NAMES = {0: "HET", 1: "EPS"}
SCAFFOLD_GREY = "#8c8c8c"
UM = 1e6


def _check_cells(positions_m, radii_m, species):
    pos = np.asarray(positions_m, dtype=np.float64).reshape(-1, 3)
    rad = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    spc = np.asarray(species).reshape(-1)
    if not (len(pos) == len(rad) == len(spc)):
        raise InputError("positions_m/radii_m/species", (len(pos), len(rad), len(spc)),
                         "must have the same length n")
    return pos, rad, spc


def render_scene(
    path_png,
    *,
    scaffold=None,
    positions_m,
    radii_m,
    species,
    box_m,
    title: str = "",
    spacing_m: float | None = None,
    window_size: tuple[int, int] = (1200, 900),
) -> Path:
    """Render the scaffold surface (semi-transparent grey) and the cells as spheres coloured
    by species to ``path_png``, offscreen. Cells are drawn as glyphs (one sphere source,
    scaled per cell), which handles 10^5 cells in seconds. ``spacing_m``: grid spacing for
    the scaffold surface (default box_x / 100)."""
    import pyvista as pv

    from porofilm.geometry.export import surface_mesh

    box = np.asarray(box_m, dtype=np.float64) * UM
    pos, rad, spc = _check_cells(positions_m, radii_m, species)
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background("white")
    outline = pv.Box(bounds=(0, box[0], 0, box[1], 0, box[2]))
    plotter.add_mesh(outline, style="wireframe", color="black", line_width=1)
    if scaffold is not None:
        verts, faces = surface_mesh(scaffold, spacing_m or scaffold.box_m[0] / 100)
        cells = np.column_stack([np.full(len(faces), 3), faces]).ravel()
        surface = pv.PolyData(verts * UM, cells)
        plotter.add_mesh(surface, color=SCAFFOLD_GREY, opacity=0.35, smooth_shading=True)
    for code, colour in SPECIES_COLOURS.items():
        sel = spc == code
        if not sel.any():
            continue
        cloud = pv.PolyData(pos[sel] * UM)
        cloud.point_data["diameter"] = 2.0 * rad[sel] * UM
        resolution = 12 if sel.sum() < 20000 else 6
        glyphs = cloud.glyph(scale="diameter", orient=False,
                             geom=pv.Sphere(radius=0.5, theta_resolution=resolution,
                                            phi_resolution=resolution))
        plotter.add_mesh(glyphs, color=colour, smooth_shading=True,
                         label=f"{SPECIES_NAMES[code]} ({int(sel.sum())})")
    if len(pos):
        plotter.add_legend(bcolor="white", face="circle", size=(0.24, 0.1), loc="upper left")
    plotter.show_bounds(xtitle="x (um)", ytitle="y (um)", ztitle="z (um)", color="black",
                        font_size=10, location="outer", bounds=(0, box[0], 0, box[1], 0, box[2]))
    if title:
        plotter.add_text(title, position="upper_edge", font_size=12, color="black")
    centre = 0.5 * box
    plotter.camera.focal_point = tuple(centre)
    plotter.camera.position = tuple(centre + np.array([1.9, -2.4, 1.2]) * box.max())
    plotter.camera.up = (0.0, 0.0, 1.0)
    plotter.reset_camera_clipping_range()
    path = Path(path_png)
    plotter.screenshot(str(path))
    plotter.close()
    return path


def render_slice(
    path_png,
    *,
    scaffold=None,
    positions_m,
    radii_m,
    species,
    box_m,
    axis: str = "y",
    position_m: float | None = None,
    thickness_m: float = 2e-6,
    title: str = "",
    resolution: int = 400,
) -> Path:
    """A 2-D slice view like the seed paper's Figure 8C: the scaffold cut by the plane
    ``axis`` = ``position_m`` (default mid-box) in grey, and the cells whose centres lie in
    the slab of ``thickness_m`` around it drawn as circles of their radius, coloured by
    species; axes in um."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Patch

    axes_of = {"x": (1, 2), "y": (0, 2), "z": (0, 1)}
    if axis not in axes_of:
        raise InputError("axis", axis, "must be one of x, y, z")
    normal = "xyz".index(axis)
    h_axis, v_axis = axes_of[axis]
    box = np.asarray(box_m, dtype=np.float64)
    plane = 0.5 * box[normal] if position_m is None else float(position_m)
    pos, rad, spc = _check_cells(positions_m, radii_m, species)

    fig, ax = plt.subplots(figsize=(6.4, 6.4 * box[v_axis] / box[h_axis] * 0.9 + 0.6))
    if scaffold is not None:
        solid = scaffold.plane_solid(axis, plane, resolution)
        ax.imshow(np.where(solid, 0.62, 1.0), cmap="gray", vmin=0, vmax=1, origin="lower",
                  extent=(0, box[h_axis] * UM, 0, box[v_axis] * UM), interpolation="nearest")
    offset = np.abs(pos[:, normal] - plane)
    cut = offset < 0.5 * thickness_m
    for code, colour in SPECIES_COLOURS.items():
        sel = cut & (spc == code)
        patches = [Circle((p[h_axis] * UM, p[v_axis] * UM), r * UM)
                   for p, r in zip(pos[sel], rad[sel], strict=True)]
        ax.add_collection(PatchCollection(patches, facecolor=colour, edgecolor="none"))
    handles = [Patch(color=c, label=f"{SPECIES_NAMES[k]}") for k, c in SPECIES_COLOURS.items()]
    if scaffold is not None:
        handles.append(Patch(color=SCAFFOLD_GREY, label="scaffold"))
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_xlim(0, box[h_axis] * UM)
    ax.set_ylim(0, box[v_axis] * UM)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{'xyz'[h_axis]} (um)")
    ax.set_ylabel(f"{'xyz'[v_axis]} (um)")
    ax.set_title(title or f"slice {axis} = {plane * UM:.1f} um, {thickness_m * UM:.1f} um thick")
    fig.tight_layout()
    path = Path(path_png)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
