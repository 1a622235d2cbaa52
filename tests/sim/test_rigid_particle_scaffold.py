"""The rigid-particle scaffold law (``[scaffold] contact = "nufeb"``) against the sum of NUFEB's
pair laws over the seed study's lattice of scaffold spheres."""

import math

import numpy as np
import pytest

from porofilm.geometry import make_scaffold
from porofilm.scenario import BoxSpec, GridSpec, InoculumSpec, MechanicsParams, RegionsSpec, Scenario, ScaffoldSpec
from porofilm.sim.kernels.neighbors import close_block_gaps
from porofilm.sim.kernels.scaffold import (
    lattice_candidates,
    lattice_columns,
    listed_lattice_scaffold_forces,
    rigid_particle_scaffold_forces,
)
from porofilm.sim.scaffold_contact import ScaffoldContact, scaffold_sphere_cells, scaffold_sphere_lattice
from porofilm.sim.simulation import Simulation
from porofilm.sim.state import ParticleState

BOX = (20e-6, 20e-6, 20e-6)
MATERIAL = (6e-6, 14e-6)
SPHERES = ScaffoldSpec(family="membrane", n_unit=2, d_bar=0.2)
SPACING = SPHERES.particle_spacing_m
SPHERE_RADIUS = SPHERES.particle_diameter_m / 2


def pair_sum_force(cell, inner, outer, binding, mechanics, centres=None, listed_from=None):
    """Force (3,) N on a cell from lattice spheres (by default every one in the slab's lowest
    3 um), by NUFEB's pair laws: gran/hooke contact on inner radii, epsadh flag 1 on the spheres
    within the neighbour skin of ``listed_from`` (3,) m, where the cell was at the list build
    (default: where it is)."""
    if centres is None:
        n = int(round(BOX[0] / SPACING))
        axis = (np.arange(n) + 0.5) * SPACING
        layers = axis[(axis > MATERIAL[0]) & (axis < MATERIAL[0] + 3e-6)]
        gx, gy, gz = np.meshgrid(axis, axis, layers, indexing="ij")
        centres = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
        delta = cell - centres
        delta[:, :2] -= BOX[0] * np.round(delta[:, :2] / BOX[0])
    else:
        delta = cell - centres
    d = np.linalg.norm(delta, axis=1)
    at_build = d
    if listed_from is not None:
        offset = listed_from - cell
        offset[:2] -= BOX[0] * np.round(offset[:2] / BOX[0])
        at_build = np.linalg.norm(delta + offset, axis=1)
    contact_sum = inner + SPHERE_RADIUS
    outer_sum = outer + SPHERE_RADIUS
    force = np.where(d < contact_sum, mechanics.contact_stiffness_n_m * (contact_sum - d), 0.0)
    adhesive = (d > outer_sum) & (d < 2 * outer_sum) & (at_build < contact_sum + mechanics.neighbour_skin_m)
    mass_sum = binding + SPHERES.particle_mass_kg
    force -= np.where(adhesive, mass_sum * mechanics.adhesion_stiffness_per_s2 * (d - outer_sum), 0.0)
    return (force[:, None] * delta / d[:, None]).sum(axis=0)


def law_force_z(scaffold, cell, inner, outer, binding, mechanics):
    spec = scaffold.kernel_spec()
    forces = np.zeros((1, 3))
    rigid_particle_scaffold_forces(
        np.array([cell]), np.zeros(1, dtype=np.int64), np.array([inner]), np.array([outer]), np.array([binding]), 1, spec.code, spec.params,
        spec.grid, spec.grid_origin_m, spec.grid_spacing_m, SPHERE_RADIUS, SPACING,
        SPHERES.outer_layer_depth_fraction * SPACING, SPHERES.particle_mass_kg, mechanics.contact_stiffness_n_m,
        mechanics.adhesion_stiffness_per_s2, np.full(2, inner + SPHERE_RADIUS + mechanics.neighbour_skin_m), forces,
        np.zeros(1),
    )
    return forces[0]


@pytest.mark.parametrize("gap_um", [0.15, 0.3, 0.55, 0.8, 1.0])
def test_layer_law_is_the_lateral_mean_of_the_pair_sum(gap_um):
    # below the membrane's solid lower face (holes at the unit-cell centres, far away); the
    # lattice's first plane lies h / 2 above the face, as outer_layer_depth_fraction = 0.5 says
    scaffold = make_scaffold("membrane", 2, 0.2, box_m=BOX, material_z_m=MATERIAL)
    mechanics = MechanicsParams()
    inner, outer, binding = 0.5e-6, 0.6e-6, 2e-17
    z = MATERIAL[0] - gap_um * 1e-6
    offsets = (np.arange(16) + 0.5) / 16 * SPACING
    direct = np.mean([
        pair_sum_force(np.array([0.4e-6 + ox, 0.4e-6 + oy, z]), inner, outer, binding, mechanics)[2]
        for ox in offsets for oy in offsets
    ])
    law = law_force_z(scaffold, np.array([0.6e-6, 0.6e-6, z]), inner, outer, binding, mechanics)
    assert law[:2] == pytest.approx([0.0, 0.0], abs=1e-6 * abs(law[2]))
    assert law[2] == pytest.approx(direct, rel=0.01, abs=1e-3 * abs(direct) + 1e-22)
    assert direct != 0.0


def test_sphere_lattice_law_is_the_pair_sum_over_the_solid_spheres():
    # a 25 um box holds 62 lattice points per side, so the periodic seam is irregular; cells
    # near the lower face, a hole's wall and the seam
    box = (25e-6, 25e-6, 20e-6)
    scenario = Scenario(
        name="lattice", steps=1, box=BoxSpec(*box), grid=GridSpec((5, 5, 4)), nutrients=None,
        regions=RegionsSpec((0.0, 6e-6), MATERIAL, (14e-6, 20e-6)), inoculum=InoculumSpec(count=1),
        scaffold=ScaffoldSpec(family="membrane", n_unit=2, d_bar=0.5),
    )
    scaffold = make_scaffold("membrane", 2, 0.5, box_m=box, material_z_m=MATERIAL)
    lattice = scaffold_sphere_lattice(scaffold, scenario)
    assert lattice.shape == (62, 62, 50)
    points = np.argwhere(lattice)
    centres = (points + 0.5) * SPACING
    centres = np.concatenate([centres + [dx, dy, 0.0] for dx in (-box[0], 0, box[0]) for dy in (-box[1], 0, box[1])])
    mechanics = MechanicsParams()
    rng = np.random.default_rng(4)
    cells = np.concatenate([
        np.column_stack([rng.uniform(0, 25e-6, 40), rng.uniform(0, 25e-6, 40), rng.uniform(5e-6, 6.3e-6, 40)]),
        np.column_stack([6.25e-6 + 2.5e-6 + rng.uniform(-0.5e-6, 0.6e-6, 40), np.full(40, 6.25e-6),
                         rng.uniform(6e-6, 14e-6, 40)]),
        np.column_stack([rng.uniform(-0.3e-6, 0.3e-6, 40) % 25e-6, rng.uniform(0, 25e-6, 40), np.full(40, 5.6e-6)]),
    ])
    inner, outer, binding = 0.55e-6, 0.65e-6, 1.5e-17
    cutoff = np.full(2, inner + SPHERE_RADIUS + mechanics.neighbour_skin_m)
    expected = np.array([pair_sum_force(c, inner, outer, binding, mechanics, centres) for c in cells])
    assert np.abs(expected).max() > 0
    # listed at the cells' positions, and listed 0.24 um away (less than half the 0.5 um Verlet
    # skin), some of them across the periodic seam since: the spheres they adhere to are those
    # within the cutoff then
    displacement = rng.normal(size=cells.shape)
    displacement *= 0.24e-6 / np.linalg.norm(displacement, axis=1)[:, None]
    wrap = np.array([box[0], box[1], np.inf])
    built_away = (cells + displacement) % wrap
    assert np.any(np.abs(built_away[:, :2] - cells[:, :2] % wrap[:2]) > box[0] / 2)
    expected_away = np.array([pair_sum_force(c, inner, outer, binding, mechanics, centres, c + e)
                              for c, e in zip(cells, displacement)])
    # the adhesion (~1e-14 N, beside contacts of up to 1e-10 N) differs for several cells
    assert np.count_nonzero(np.abs(expected_away - expected).max(axis=1) > 1e-16) >= 5
    for reference, reference_forces in ((cells % wrap, expected), (built_away, expected_away)):
        forces = listed_forces(cells % wrap, reference, inner, outer, binding, lattice, box, cutoff,
                               mechanics.verlet_skin_m, mechanics)
        assert forces == pytest.approx(reference_forces, rel=1e-9, abs=1e-12 * np.abs(reference_forces).max())


def candidate_lists(arguments, blocks, capacity):
    """(starts (n+1,), points) of ``lattice_candidates`` over ``blocks`` blocks of ``capacity``
    rows each, joined by ``close_block_gaps``."""
    n = arguments[4]
    counts, fills = np.zeros(n, dtype=np.int64), np.zeros(blocks, dtype=np.int64)
    points = np.full((blocks * capacity, 4), np.nan)
    lattice_candidates(*arguments, counts, points, capacity, fills)
    assert fills.max() < capacity
    starts = np.concatenate([[0], np.cumsum(counts)])
    assert close_block_gaps(points.reshape(-1), capacity, fills, 4) == starts[n] == fills.sum()
    return starts, points


def test_an_overflowing_block_reports_its_points_and_a_rebuild_finds_them_all():
    """A block given too few rows counts every point it found (its last row taking the rest), so
    that the caller can call again with more room; ``ScaffoldContact.rebuild`` does, from its
    first guess of one point per particle, and lists what one roomy call lists."""
    scenario = Scenario(
        name="crowd", steps=1, box=BoxSpec(*BOX), grid=GridSpec((4, 4, 4)), nutrients=None,
        regions=RegionsSpec((0.0, 6e-6), MATERIAL, (14e-6, 20e-6)), inoculum=InoculumSpec(count=1),
        scaffold=SPHERES,
    )
    contact = ScaffoldContact(make_scaffold("membrane", 2, 0.2, box_m=BOX, material_z_m=MATERIAL), scenario)
    rng = np.random.default_rng(5)
    n = 600
    state = ParticleState.empty(n)
    # cells pressed against the membrane's lower face, each within reach of several spheres
    state.add(np.column_stack([rng.uniform(0, BOX[0], n), rng.uniform(0, BOX[1], n),
                               rng.uniform(MATERIAL[0] - 0.9e-6, MATERIAL[0] - 0.3e-6, n)]), 0.5e-6, 1e-16)
    reference = state.live("positions").copy()
    arguments = (reference, state.species, state.radius, state.outer_radius, n, contact.lattice,
                 contact.lattice_columns, contact.lattice_slab, contact.box, contact.periodic, SPHERE_RADIUS,
                 SPACING, contact.adhesion_cutoff, scenario.mechanics.verlet_skin_m)
    starts, points = candidate_lists(arguments, blocks=2, capacity=64 * n)
    total = starts[n]
    # more than the first guess of one point a particle leaves room for (1.25 n + 64 rows)
    assert total > 1.25 * n + 64
    counts, fills = np.zeros(n, dtype=np.int64), np.zeros(2, dtype=np.int64)
    lattice_candidates(*arguments, counts, np.zeros((n, 4)), n // 2, fills)
    assert fills.sum() == total and fills.min() > n // 2 - 1
    assert np.array_equal(np.cumsum(counts), starts[1:])
    for threads in (1, 2):
        contact.rebuild(state, reference, threads)
        assert np.array_equal(contact.candidate_starts[:n + 1], starts)
        assert np.array_equal(contact.candidate_points[:total], points[:total])


def listed_forces(cells, reference, inner, outer, binding, lattice, box, cutoff, skin, mechanics):
    """The sphere-by-sphere law over the candidates listed from ``reference`` positions."""
    n = len(cells)
    species = np.zeros(n, dtype=np.int64)
    inner_radius, outer_radius = np.full(n, inner), np.full(n, outer)
    columns, slab, periodic = lattice_columns(lattice), np.array([0.0, box[2]]), np.array([True, True, False])
    arguments = (reference, species, inner_radius, outer_radius, n, lattice, columns, slab, np.array(box), periodic,
                 SPHERE_RADIUS, SPACING, cutoff, skin)
    starts, points = candidate_lists(arguments, blocks=1, capacity=64 * n + 64)
    # the lists do not depend on the blocks they were found in
    for blocks in (2, 3):
        other_starts, other_points = candidate_lists(arguments, blocks, capacity=64 * n + 64)
        assert np.array_equal(other_starts, starts) and np.array_equal(other_points[:starts[n]], points[:starts[n]])
    results = []
    for kernel in (listed_lattice_scaffold_forces, listed_lattice_scaffold_forces.one_thread):
        forces = np.zeros((n, 3))
        kernel(
            cells, inner_radius, outer_radius, np.full(n, binding), n, starts,
            points, reference, np.array(box), SPHERE_RADIUS, SPHERES.particle_mass_kg,
            mechanics.contact_stiffness_n_m, mechanics.adhesion_stiffness_per_s2, forces,
        )
        results.append(forces)
    # the one-thread entry point computes the same bits
    assert np.array_equal(results[0].view(np.uint64), results[1].view(np.uint64))
    return results[0]


def test_layer_law_repels_in_contact_and_attracts_in_the_adhesion_shell():
    scaffold = make_scaffold("membrane", 2, 0.2, box_m=BOX, material_z_m=MATERIAL)
    mechanics = MechanicsParams()
    inner, outer, binding = 0.5e-6, 0.6e-6, 2e-17
    below = [law_force_z(scaffold, np.array([0.6e-6, 0.6e-6, MATERIAL[0] - g]), inner, outer, binding, mechanics)[2]
             for g in (0.3e-6, 1.0e-6, 1.5e-6)]
    assert below[0] < 0  # pushed down, away from the solid above
    assert below[1] > 0  # drawn up by the spheres' adhesion
    # beyond r + r_s + skin - h / 2 of the face nothing acts
    assert below[2] == 0.0
    assert 1.5e-6 > inner + SPHERE_RADIUS + mechanics.neighbour_skin_m - SPACING / 2


def test_grid_cells_with_scaffold_spheres_count_as_biomass():
    scenario = Scenario(
        name="cells", steps=1, box=BoxSpec(*BOX), grid=GridSpec((10, 10, 10)), nutrients=None,
        regions=RegionsSpec((0.0, 6e-6), MATERIAL, (14e-6, 20e-6)), inoculum=InoculumSpec(count=1),
        scaffold=SPHERES,
    )
    scaffold = make_scaffold("membrane", 2, 0.2, box_m=BOX, material_z_m=MATERIAL)
    cells = scaffold_sphere_cells(scaffold_sphere_lattice(scaffold, scenario), scenario)
    # the slab [6, 14] um on 2 um cells: z layers 3..6 are full, the others empty; the holes
    # (radius 1 um at the unit-cell centres) are narrower than a grid cell of 2 um
    assert cells[:, :, 3:7].all()
    assert not cells[:, :, :3].any() and not cells[:, :, 7:].any()


def test_growing_cells_stay_outside_the_outermost_plane_of_spheres(constant_field):
    scenario = Scenario(
        name="press", steps=2000, seed=2, box=BoxSpec(*BOX), grid=GridSpec((4, 4, 4)), nutrients=None,
        regions=RegionsSpec((0.0, 6e-6), MATERIAL, (14e-6, 20e-6)),
        inoculum=InoculumSpec(count=120, region_z_m=(0.0, 5e-6)),
        scaffold=ScaffoldSpec(family="spheres", n_unit=2, d_bar=1.0),
    )
    scaffold = make_scaffold("spheres", 2, 1.0, box_m=BOX, material_z_m=MATERIAL)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)), scaffold=scaffold)
    assert isinstance(sim.mechanics.scaffold_kernel, ScaffoldContact)
    sim.run()
    s = scaffold.sdf(sim.state.live("positions"))
    touching = s < sim.state.live("radius") + SPHERE_RADIUS - SPACING / 2
    assert sim.state.count > 1000
    assert touching.sum() > 20
    # soft contact lets a pressed cell overlap the spheres, as in NUFEB, but no centre passes the
    # outermost plane of sphere centres
    assert s.min() > -SPHERES.outer_layer_depth_fraction * SPACING
    assert np.quantile(s, 0.01) > -0.1e-6


def test_adhesion_ranges_are_fixed_per_species_when_the_run_starts():
    # NUFEB's epsadh list: maxrad per type at the run's start (0.5 um HET, no EPS) + r_s + skin
    from porofilm.sim.scaffold_contact import adhesion_cutoffs

    cutoff = adhesion_cutoffs(0.5e-6, 0.0, SPHERE_RADIUS, MechanicsParams().neighbour_skin_m)
    assert cutoff == pytest.approx([1.25e-6, 0.75e-6])
    scaffold = make_scaffold("membrane", 2, 0.2, box_m=BOX, material_z_m=MATERIAL)
    spec = scaffold.kernel_spec()
    mechanics = MechanicsParams()
    # a grown HET (r = R = 0.65 um) 1.1 um below the face: the nearest plane of spheres lies
    # 1.3 um away, inside its own r + r_s + skin = 1.4 um but beyond the fixed 1.25 um
    cell = np.array([[0.6e-6, 0.6e-6, MATERIAL[0] - 1.1e-6]])
    forces = {}
    for label, cutoffs in (("fixed", cutoff), ("grown", np.full(2, 0.65e-6 + SPHERE_RADIUS + 0.5e-6))):
        out = np.zeros((1, 3))
        rigid_particle_scaffold_forces(
            cell, np.zeros(1, dtype=np.int64), np.array([0.65e-6]), np.array([0.65e-6]), np.array([2e-17]), 1,
            spec.code, spec.params, spec.grid, spec.grid_origin_m, spec.grid_spacing_m, SPHERE_RADIUS, SPACING,
            0.5 * SPACING, SPHERES.particle_mass_kg, mechanics.contact_stiffness_n_m,
            mechanics.adhesion_stiffness_per_s2, cutoffs, out, np.zeros(1),
        )
        forces[label] = out[0, 2]
    assert forces["fixed"] == 0.0
    assert forces["grown"] > 0.0
