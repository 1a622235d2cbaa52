"""Two-particle forces against the formulas of SPEC section 5."""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from porofilm.scenario import MechanicsParams
from porofilm.sim.kernels import forces as fk
from porofilm.sim.kernels import neighbors
from porofilm.sim.kernels import pair_ranges


def _blocks(offsets, indices, n, forces, block_rows=None):
    """(spill, block_rows, block_high, block_base) for the force pass, as Mechanics lays them out
    (``block_rows`` forces another cut)."""
    blocks, rows = fk.block_layout(n)
    if block_rows is not None:
        rows = block_rows
        blocks = max(1, -(-n // rows))
    high = np.zeros(blocks, dtype=np.int64)
    base = np.zeros(blocks, dtype=np.int64)
    total = fk.block_extents(offsets, indices, n, rows, high, base)
    return np.full((total, 3), np.nan), rows, high, base


def _pair(distance, r=(0.5e-6, 0.5e-6), R=None, m=(7.854e-17, 7.854e-17), eps_mass=(0.0, 0.0),
          species=(0, 0), v=((0, 0, 0), (0, 0, 0)), adhesion_cutoff=None, ke=1e8, built_at=None):
    """Forces on a pair ``distance`` (m) apart along x, its list built when it was ``built_at``
    (m, default the same) apart: the same bits whether the pass tests the pair's reach first or
    not."""
    built_at = distance if built_at is None else built_at
    positions = np.array([[10e-6, 10e-6, 10e-6], [10e-6 + built_at, 10e-6, 10e-6]])
    velocities = np.array(v, dtype=float)
    radius = np.array(r)
    outer = np.array(R if R is not None else r)
    mass = np.array(m)
    shell = np.array(eps_mass)
    spec = np.array(species, dtype=np.int8)
    if adhesion_cutoff is None:  # NUFEB's epsadh list for a 1 um inoculum: 1.5 / 1.0 / none
        adhesion_cutoff = np.array([[1.5e-6, 1.0e-6], [1.0e-6, 0.0]])
    box, periodic = np.array([50e-6] * 3), np.array([True, True, False])
    pruning = neighbors.ListPruning(spec, outer, adhesion_cutoff, abs(distance - built_at))
    sorted_positions, _, starts, n_cells, _ = _sorted_by_cell(positions, radius, box, 3e-6)
    assert np.array_equal(sorted_positions, positions)
    offsets, indices = neighbors.build_neighbour_list(positions, radius, starts, n_cells, box, periodic, 3e-6, pruning)
    positions[1, 0] = 10e-6 + distance
    p = MechanicsParams()
    binding = np.zeros(2)
    fk.binding_masses(spec, mass, shell, 2, binding)
    results = []
    for skip_idle in (False, True):
        forces = np.zeros((2, 3))
        # far from both walls and without drag: the pair alone
        fk.particle_forces(positions, velocities, radius, outer, mass, binding, offsets, indices, 2,
                           box, periodic, 3e-6, p.contact_stiffness_n_m,
                           p.contact_damping_per_s, ke, p.wall_stiffness_n_m, p.wall_damping_per_s,
                           p.wall_tangential_stiffness_n_m, p.wall_friction, 10.0, True, np.inf, p.anchor_stiffness,
                           0.0, skip_idle, np.zeros((2, 2, 3)), forces, *_blocks(offsets, indices, 2, forces))
        results.append(forces)
    assert np.array_equal(results[0].view(np.uint64), results[1].view(np.uint64))
    return results[0]


def test_hookean_contact_with_damping_matches_formula():
    d = 0.9e-6
    v = ((-2e-9, 0, 0), (1e-9, 0, 0))  # approaching along x
    forces = _pair(d, v=v)
    m_eff = 7.854e-17 / 2
    v_n = (-2e-9 - 1e-9) * (-1.0)  # (v_i - v_j) . n_ij, n_ij = (x_i - x_j)/d = -x
    expected = (1e-4 * (1e-6 - d) - m_eff * 1e-5 * v_n) * -1.0
    assert forces[0, 0] == pytest.approx(expected, rel=1e-12)
    assert forces[1, 0] == pytest.approx(-expected, rel=1e-12)
    assert np.all(forces[:, 1:] == 0)


def test_no_force_between_separated_cells_without_eps():
    assert np.all(_pair(1.2e-6) == 0)


def test_eps_adhesion_matches_formula_inside_range_only():
    r = (0.5e-6, 0.5e-6)
    R = (0.55e-6, 0.55e-6)
    shell = (2e-17, 3e-17)
    d = 1.3e-6  # R_i + R_j = 1.1 um < d < 2.2 um and d < NUFEB's HET-HET list cutoff 1.5 um
    forces = _pair(d, r=r, R=R, eps_mass=shell)
    expected = (shell[0] + shell[1]) * 1e8 * (d - 1.1e-6)  # attraction: i pulled towards +x
    assert forces[0, 0] == pytest.approx(expected, rel=1e-12)
    assert forces[1, 0] == pytest.approx(-expected, rel=1e-12)
    # beyond the list cutoff (NUFEB mode) nothing acts, without the limit it does
    far = 1.6e-6
    assert np.all(_pair(far, r=r, R=R, eps_mass=shell) == 0)
    unlimited = _pair(far, r=r, R=R, eps_mass=shell, adhesion_cutoff=np.ones((2, 2)))
    assert unlimited[0, 0] == pytest.approx((5e-17) * 1e8 * (far - 1.1e-6), rel=1e-12)
    # an EPS particle binds with its own mass, within the HET-EPS cutoff (1.0 um in NUFEB's list,
    # so only without that limit at this distance)
    eps_particle = _pair(d, r=r, R=R, m=(7.854e-17, 4e-17), eps_mass=(2e-17, 0.0), species=(0, 1),
                         adhesion_cutoff=np.ones((2, 2)))
    assert eps_particle[0, 0] == pytest.approx((2e-17 + 4e-17) * 1e8 * (d - 1.1e-6), rel=1e-12)
    assert np.all(_pair(d, r=r, R=R, m=(7.854e-17, 4e-17), eps_mass=(2e-17, 0.0), species=(0, 1)) == 0)


def _skips_only_zero_forces(dx, dy, dz, r, R, adheres):
    """Whether :func:`pair_ranges.may_act` lets through every pair whose force is not exactly 0."""
    velocities = np.array([[3e-9, -1e-9, 2e-9], [-1e-9, 2e-9, 0.0]])
    radius, outer = np.array(r), np.array(R)
    mass, binding = np.array([7.9e-17, 5.1e-17]), np.array([2e-17, 3e-17])
    dsq = dx * dx + dy * dy + dz * dz
    force = fk._pair_force(dx, dy, dz, dsq, radius[0] + radius[1], outer[0] + outer[1], *velocities[0], mass[0],
                           binding[0], 1, adheres, velocities, mass, binding, 1e-4, 1e-5, 1e8)
    acts = pair_ranges.may_act(dsq, radius[0] + radius[1], outer[0] + outer[1], adheres)
    return acts or not np.any(force)


@given(st.floats(0.2e-6, 0.9e-6), st.floats(0.2e-6, 0.9e-6), st.floats(0.0, 0.3e-6), st.floats(0.0, 0.3e-6),
       st.floats(0.0, 5e-6), st.floats(0.0, 2 * np.pi), st.floats(0.0, np.pi), st.booleans())
@settings(max_examples=400, deadline=None)
def test_pairs_skipped_by_the_reach_test_feel_no_force(ri, rj, shell_i, shell_j, d, azimuth, polar, adheres):
    direction = (np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar))
    assert _skips_only_zero_forces(*(d * c for c in direction), (ri, rj), (ri + shell_i, rj + shell_j), adheres)


@pytest.mark.parametrize("adheres", [False, True])
def test_the_reach_test_keeps_pairs_at_the_edges_of_both_laws(adheres):
    r, R = (0.41e-6, 0.37e-6), (0.53e-6, 0.44e-6)
    for edge in (sum(r), sum(R), 2 * sum(R)):  # contact ends, adhesion starts, adhesion ends
        for d in (np.nextafter(edge, 0), edge, np.nextafter(edge, 1), edge * (1 - 1e-12), edge * (1 + 1e-12)):
            for direction in ((1, 0, 0), (0.6, 0.8, 0), (1 / 3, 2 / 3, 2 / 3)):
                assert _skips_only_zero_forces(*(d * c for c in direction), r, R, adheres)
    assert pair_ranges.may_act(float("nan"), sum(r), sum(R), adheres)
    assert not pair_ranges.may_act((2 * sum(R) * 1.01) ** 2, sum(r), sum(R), adheres)
    assert pair_ranges.may_act((sum(R) * 1.5) ** 2, sum(r), sum(R), True)
    assert not pair_ranges.may_act((sum(R) * 1.5) ** 2, sum(r), sum(R), False)


def test_adhesion_pairs_are_those_of_the_last_list_build():
    """NUFEB's epsadh keeps the pairs of its last list build: a pair listed within the cutoff
    adheres after moving beyond it (up to 2 (R_i + R_j)), one that was beyond it does not after
    moving within, until the next build."""
    r, R, shell = (0.5e-6, 0.5e-6), (0.55e-6, 0.55e-6), (2e-17, 3e-17)
    apart = _pair(1.7e-6, r=r, R=R, eps_mass=shell, built_at=1.4e-6)
    assert apart[0, 0] == pytest.approx(5e-17 * 1e8 * (1.7e-6 - 1.1e-6), rel=1e-12)
    assert np.all(_pair(1.7e-6, r=r, R=R, eps_mass=shell) == 0)
    assert np.all(_pair(1.3e-6, r=r, R=R, eps_mass=shell, built_at=1.6e-6) == 0)
    assert _pair(1.3e-6, r=r, R=R, eps_mass=shell)[0, 0] > 0
    # beyond 2 (R_i + R_j) even a listed pair lets go; contact never waits for a build
    assert np.all(_pair(2.3e-6, r=r, R=R, eps_mass=shell, built_at=1.4e-6) == 0)
    assert _pair(0.9e-6, r=r, R=R, built_at=1.6e-6)[0, 0] < 0


def test_adhesion_cutoffs_are_nufebs_epsadh_list():
    from porofilm.scenario import Scenario
    from porofilm.sim.mechanics import Mechanics

    cutoff = Mechanics.adhesion_cutoffs(Scenario())
    assert cutoff == pytest.approx(np.array([[1.5e-6, 1.0e-6], [1.0e-6, 0.0]]))


def _body_forces(positions, velocities, radius, outer, mass, binding, p, shear, forces, update_history=True):
    """Walls, anchoring and drag alone: particle_forces with an empty neighbour list."""
    n = positions.shape[0]
    offsets, indices = np.zeros(n + 1, dtype=np.int64), np.zeros(0, dtype=np.uint32)
    fk.particle_forces(positions, velocities, radius, outer, mass, binding,
                       offsets, indices, n, np.array([50e-6] * 3),
                       np.array([True, True, False]), 3e-6, p.contact_stiffness_n_m, p.contact_damping_per_s,
                       p.adhesion_stiffness_per_s2, p.wall_stiffness_n_m, p.wall_damping_per_s, p.wall_tangential_stiffness_n_m,
                       p.wall_friction, 10.0, update_history, np.inf, p.anchor_stiffness, p.drag_kg_s, False, shear,
                       forces, *_blocks(offsets, indices, n, forces))


def test_wall_contact_and_anchoring():
    positions = np.array([[5e-6, 5e-6, 0.4e-6], [5e-6, 5e-6, 3e-6]])
    velocities = np.zeros((2, 3))
    radius = np.array([0.5e-6, 0.5e-6])
    outer = np.array([0.6e-6, 0.6e-6])
    mass = np.array([7.854e-17, 7.854e-17])
    shell = np.array([1e-17, 1e-17])
    species = np.zeros(2, dtype=np.int8)
    forces = np.zeros((2, 3))
    shear = np.zeros((2, 2, 3))
    p = MechanicsParams()
    binding = np.zeros(2)
    fk.binding_masses(species, mass, shell, 2, binding)
    _body_forces(positions, velocities, radius, outer, mass, binding, p, shear, forces)
    # particle 0: wall overlap 0.1 um plus anchoring (d = 0.4 um <= sqrt(2) R)
    expected = 2000 * 0.1e-6 + 50 * 1e-17 * (0.6e-6 - 0.4e-6)
    assert forces[0, 2] == pytest.approx(expected, rel=1e-12)
    # particle 1: too far from both walls
    assert np.all(forces[1] == 0)


def test_wall_tangential_spring_is_capped_by_coulomb_friction():
    positions = np.array([[5e-6, 5e-6, 0.5e-6 - 1e-9]])
    velocities = np.array([[1e-11, 0.0, 0.0]])
    shear = np.zeros((1, 2, 3))
    forces = np.zeros((1, 3))
    p = MechanicsParams(drag_kg_s=0.0, anchor_stiffness=0.0, wall_damping_per_s=0.0)
    args = (np.array([0.5e-6]), np.array([0.5e-6]), np.array([7.854e-17]), np.array([0.0]), p)
    _body_forces(positions, velocities, *args, shear, forces)
    normal = 2000 * 1e-9
    assert forces[0, 0] == pytest.approx(-p.wall_tangential_stiffness_n_m * 1e-10, rel=1e-12)
    for _ in range(2000):
        _body_forces(positions, velocities, *args, shear, forces)
    assert forces[0, 0] == pytest.approx(-1.5 * normal, rel=1e-12)


def _sorted_by_cell(positions, radius, box, reach):
    """Positions and radii sorted by cell for lists within r_i + r_j + reach (m), with the cell
    starts, the cells per axis and the cell size (m)."""
    n = positions.shape[0]
    cutoff = 2 * radius.max() + reach
    n_cells, sizes = neighbors.cell_grid(box, cutoff)
    keys = neighbors.cell_keys(positions, n, sizes, n_cells)
    order = np.argsort(keys, kind="stable")
    starts = neighbors.cell_starts(keys[order], int(np.prod(n_cells)))
    return positions[order], radius[order], starts, n_cells, cutoff


def _sorted_neighbour_list(positions, radius, box, periodic, reach, builder=None):
    """Positions and radii sorted by cell, with their neighbour list (offsets, indices) from
    ``builder`` (a one-off build without one) and its cell size (m)."""
    positions, radius, starts, n_cells, cutoff = _sorted_by_cell(positions, radius, box, reach)
    if builder is None:
        offsets, indices = neighbors.build_neighbour_list(positions, radius, starts, n_cells, box, periodic, reach)
    else:
        offsets, indices = builder.build(positions, radius, starts, n_cells, box, periodic, reach)
    return positions, radius, offsets, indices, cutoff


def _assert_lists_exactly_the_pairs_in_range(positions, radius, offsets, indices, box, periodic, reach):
    """The list holds every pair i < j closer than r_i + r_j + reach and no other; returns how
    many there are."""
    n = positions.shape[0]
    distance = np.linalg.norm(_pair_deltas(positions, box, periodic), axis=-1)
    expected = np.triu(distance < radius[:, None] + radius[None, :] + reach, k=1)
    found = np.zeros((n, n), dtype=bool)
    for i in range(n):
        found[i, indices[offsets[i]:offsets[i + 1]]] = True
    assert (found == expected).all()
    return int(expected.sum())


def _pair_deltas(positions, box, periodic):
    """x_i - x_j for every pair, (n, n, 3), as the minimum image on the periodic axes."""
    delta = positions[:, None, :] - positions[None, :, :]
    for axis in (0, 1):
        if periodic[axis]:
            delta[..., axis] -= box[axis] * np.round(delta[..., axis] / box[axis])
    return delta


@pytest.mark.parametrize(
    "box, periodic",
    [
        ((12e-6, 12e-6, 12e-6), (True, False, False)),
        ((21e-6, 5e-6, 9e-6), (True, True, False)),  # odd column count, 2 periodic y columns
        ((3e-6, 30e-6, 12e-6), (False, True, False)),  # a single x column
    ],
)
def test_neighbour_list_finds_exactly_the_pairs_in_range(box, periodic, rng=np.random.default_rng(4)):
    box = np.array(box)
    n = int(400 * np.prod(box) / 12e-6**3)
    positions = rng.uniform(0, 1, (n, 3)) * box
    radius = rng.uniform(0.3e-6, 0.7e-6, n)
    periodic = np.array(periodic)
    reach = 0.6e-6
    positions, radius, offsets, indices, _ = _sorted_neighbour_list(positions, radius, box, periodic, reach)
    pairs = _assert_lists_exactly_the_pairs_in_range(positions, radius, offsets, indices, box, periodic, reach)
    assert pairs > n  # the test is not empty


def test_neighbour_list_builder_grows_and_reuses_its_buffers(rng=np.random.default_rng(6)):
    """A list denser than the first guess (16 pairs a particle) overflows the blocks and is
    scanned again into larger ones; a sparser one after it fits in the buffers kept."""
    box, periodic = np.array([10e-6] * 3), np.array([True, True, False])
    n = 300
    builder = neighbors.NeighbourListBuilder()
    for reach in (3.5e-6, 0.4e-6):
        positions = rng.uniform(0, 1, (n, 3)) * box
        radius = rng.uniform(0.3e-6, 0.5e-6, n)
        positions, radius, offsets, indices, _ = _sorted_neighbour_list(
            positions, radius, box, periodic, reach, builder
        )
        pairs = _assert_lists_exactly_the_pairs_in_range(positions, radius, offsets, indices, box, periodic, reach)
        if reach > 1e-6:
            assert pairs > 2 * 1.25 * 16 * n  # twice what the first blocks hold
            buffer_size = builder._out.shape[0]
    assert builder._out.shape[0] == buffer_size


def test_a_row_whose_hits_overflow_before_its_pruning_is_scanned_again(rng=np.random.default_rng(8)):
    """Each row is pruned right after its scan, so a block must hold one row's hits beside its
    kept pairs: a row that overflows is found and its block scanned again with more room."""
    box, periodic = np.array([10e-6] * 3), np.array([True, True, False])
    n, reach = 300, 3.5e-6
    positions, radius, starts, n_cells, _ = _sorted_by_cell(
        rng.uniform(0, 1, (n, 3)) * box, rng.uniform(0.3e-6, 0.5e-6, n), box, reach
    )
    pruning = neighbors.ListPruning(np.zeros(n, dtype=np.int8), radius, np.zeros((2, 2)), 0.0)
    roomy = neighbors.build_neighbour_list(positions, radius, starts, n_cells, box, periodic, reach, pruning)
    every = neighbors.build_neighbour_list(positions, radius, starts, n_cells, box, periodic, reach)
    assert np.diff(every[0]).max() > 64 > np.diff(roomy[0]).max()  # rows of hits longer than the slack
    tight = neighbors.NeighbourListBuilder()
    tight._pairs_per_particle = 0.0  # a first guess of 64 slots a block
    offsets, indices = tight.build(positions, radius, starts, n_cells, box, periodic, reach, pruning)
    assert np.array_equal(offsets, roomy[0]) and np.array_equal(indices, roomy[1])
    assert tight._out.shape[0] > 64


def _random_packing(n, side, rng):
    """n random cells of mixed species in a cube of this side (m), x and y periodic, with their
    sorted neighbour list and the particle arrays the force pass reads."""
    box = np.array([side] * 3)
    periodic = np.array([True, True, False])
    reach, travel = 0.7e-6, 0.3e-6
    positions, radius, starts, n_cells, cutoff = _sorted_by_cell(
        rng.uniform(0, 1, (n, 3)) * box, rng.uniform(0.4e-6, 0.68e-6, n), box, reach
    )
    velocities = rng.normal(0, 1e-9, (n, 3))
    mass = 150.0 * 4 / 3 * np.pi * radius**3
    outer = 1.15 * radius
    binding = 30.0 * 4 / 3 * np.pi * (outer**3 - radius**3)
    species = (rng.random(n) < 0.4).astype(np.int8)
    adhesion_cutoff = np.array([[1.5e-6, 1.2e-6], [1.2e-6, 1.1e-6]])
    builder = neighbors.NeighbourListBuilder()
    every = [a.copy() for a in builder.build(positions, radius, starts, n_cells, box, periodic, reach)]
    pruning = neighbors.ListPruning(species, outer, adhesion_cutoff, travel)
    offsets, indices = builder.build(positions, radius, starts, n_cells, box, periodic, reach, pruning)
    # the pruned list is the full one, in its order, less the pairs that cannot act within the travel
    rows = np.repeat(np.arange(n), np.diff(every[0]))
    partners = every[1].astype(np.int64)
    delta = positions[rows] - positions[partners]
    delta[:, :2] -= box[:2] * np.round(delta[:, :2] / box[:2])  # x and y periodic
    d = np.linalg.norm(delta, axis=-1)
    radius_sum, outer_sum = radius[rows] + radius[partners], outer[rows] + outer[partners]
    adheres = d < adhesion_cutoff[species[rows], species[partners]]
    stays = d < np.where(adheres, np.maximum(radius_sum, 2 * outer_sum), radius_sum) + travel
    assert 0 < stays.sum() < stays.size
    assert np.array_equal(offsets, np.concatenate([[0], np.cumsum(np.bincount(rows[stays], minlength=n))]))
    assert np.array_equal(indices, (partners | np.where(adheres, pair_ranges.ADHERES, 0))[stays].astype(np.uint32))
    # the build counts the listed pairs within contact, or adhering within their adhesion range
    acting = (d < radius_sum) | (adheres & (d > outer_sum) & (d < 2 * outer_sum))
    assert 0 < builder.acting_pairs == np.count_nonzero(acting) < indices.shape[0]
    return (box, periodic, positions, radius, offsets, indices.copy(), cutoff, velocities, mass, outer, binding,
            species, adhesion_cutoff)


@pytest.mark.parametrize("skip_idle", [False, True])
@pytest.mark.parametrize("block_rows", [None, 7, 100])
def test_pair_forces_equal_a_direct_sum_over_pairs_for_any_block_cut(block_rows, skip_idle,
                                                                      rng=np.random.default_rng(9)):
    n, side = 300, 8e-6
    (box, periodic, positions, radius, offsets, indices, cutoff, velocities, mass, outer, binding, species,
     adhesion_cutoff) = _random_packing(n, side, rng)
    p = MechanicsParams(drag_kg_s=0.0, anchor_stiffness=0.0, wall_stiffness_n_m=0.0, wall_damping_per_s=0.0)
    forces = np.full((n, 3), np.nan)  # overwritten, not accumulated
    fk.particle_forces(positions, velocities, radius, outer, mass, binding, offsets, indices, n, box,
                       periodic, cutoff, p.contact_stiffness_n_m, p.contact_damping_per_s, p.adhesion_stiffness_per_s2,
                       0.0, 0.0, 0.0, p.wall_friction, 10.0, True, np.inf, 0.0, 0.0, skip_idle,
                       np.zeros((n, 2, 3)), forces, *_blocks(offsets, indices, n, forces, block_rows))
    # every pair within reach, directly (SPEC section 5)
    delta = _pair_deltas(positions, box, periodic)
    d = np.linalg.norm(delta, axis=-1)
    np.fill_diagonal(d, np.inf)
    unit = delta / d[..., None]
    radsum = radius[:, None] + radius[None, :]
    outer_sum = outer[:, None] + outer[None, :]
    vn = np.einsum("ijk,ijk->ij", velocities[:, None, :] - velocities[None, :, :], unit)
    m_eff = mass[:, None] * mass[None, :] / (mass[:, None] + mass[None, :])
    contact = np.where(d < radsum, p.contact_stiffness_n_m * (radsum - d) - m_eff * p.contact_damping_per_s * vn, 0.0)
    adhesive = (d > outer_sum) & (d < 2 * outer_sum) & (d < adhesion_cutoff[species[:, None], species[None, :]])
    adhesion = np.where(adhesive, -(binding[:, None] + binding[None, :]) * p.adhesion_stiffness_per_s2 * (d - outer_sum), 0.0)
    expected = ((contact + adhesion)[..., None] * unit).sum(axis=1)
    assert np.count_nonzero(contact) > n and np.count_nonzero(adhesion) > n
    np.testing.assert_allclose(forces, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def test_the_block_partition_depends_on_the_count_only_and_every_pass_sums_the_same_forces(rng=np.random.default_rng(11)):
    import numba

    from porofilm.cpu import usable_threads

    n, side = 3 * fk.MIN_BLOCK_ROWS + 17, 14e-6
    assert fk.block_layout(n) == (3, fk.MIN_BLOCK_ROWS + 6)
    assert fk.block_layout(10**9)[0] == fk.MAX_BLOCKS and fk.block_layout(5) == (1, 5)
    (box, periodic, positions, radius, offsets, indices, cutoff, velocities, mass, outer, binding, species,
     adhesion_cutoff) = _random_packing(n, side, rng)
    p = MechanicsParams()
    results = []
    before = numba.get_num_threads()
    try:
        # the parallel pass on 1, 2 and every usable thread, then the one-thread pass, each
        # computing every listed pair and only those that may act
        for kernel, threads in [*((fk.particle_forces, t) for t in sorted({1, 2, usable_threads()})),
                                (fk.particle_forces.one_thread, 1)]:
            numba.set_num_threads(min(threads, usable_threads()))
            for skip_idle in (False, True):
                forces = np.full((n, 3), np.nan)
                kernel(positions, velocities, radius, outer, mass, binding, offsets, indices, n,
                       box, periodic, cutoff, p.contact_stiffness_n_m, p.contact_damping_per_s,
                       p.adhesion_stiffness_per_s2, p.wall_stiffness_n_m, p.wall_damping_per_s,
                       p.wall_tangential_stiffness_n_m, p.wall_friction, 10.0, True, np.inf,
                       p.anchor_stiffness, p.drag_kg_s, skip_idle, np.zeros((n, 2, 3)), forces,
                       *_blocks(offsets, indices, n, forces))
                results.append(forces)
    finally:
        numba.set_num_threads(before)
    assert np.isfinite(results[0]).all() and np.abs(results[0]).max() > 0
    for other in results[1:]:
        assert np.array_equal(other.view(np.uint64), results[0].view(np.uint64))
