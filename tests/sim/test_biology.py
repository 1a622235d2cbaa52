"""Growth, division and EPS extraction against SPEC sections 2-4."""

import math

import numpy as np
import pytest

from porofilm.params import MonodParams
from porofilm.scenario import CellParams
from porofilm.sim.kernels import biology as bk
from porofilm.sim.state import EPS, HET, ParticleState

CELLS = CellParams()
BOX = np.array([50e-6, 50e-6, 50e-6])
PERIODIC = np.array([True, True, False])


def _grow(state, s=1e-4, o=1e-4):
    g = MonodParams()
    shape = (2, 2, 2)
    bk.grow(state.positions, state.radius, state.outer_radius, state.mass, state.eps_mass, state.species,
            state.count, 25e-6, np.full(shape, s), np.full(shape, o), g.mu_max_per_s, g.ks_substrate_kg_m3,
            g.ks_oxygen_kg_m3, g.yield_het, g.yield_eps, g.decay_per_s, g.maintenance_per_s,
            CELLS.het_density_kg_m3, CELLS.eps_density_kg_m3, 1000.0)


def _single_cell(diameter=1e-6):
    state = ParticleState.empty(16)
    mass = CELLS.het_density_kg_m3 * math.pi / 6 * diameter**3
    state.add(np.array([[20e-6, 20e-6, 20e-6]]), radius=diameter / 2, mass=mass)
    return state


def test_isolated_cell_grows_by_1_203_per_biology_step():
    state = _single_cell()
    m0 = state.mass[0]
    _grow(state)
    # mu S/(Ks+S) dt = 2.8e-4 * 1e-4/1.35e-4 * 1000 = 0.2074 (SPEC 9 quotes x1.203 from NUFEB's output)
    assert state.mass[0] / m0 == pytest.approx(1.203, abs=0.005)
    assert state.mass[0] / m0 == pytest.approx(1 + 2.8e-4 * 1e-4 / (3.5e-5 + 1e-4) * 1000, rel=1e-12)
    shell = (0.18 / 0.61) * 2.8e-4 * 1e-4 / 1.35e-4 * state.mass[0] * 1000
    assert state.eps_mass[0] == pytest.approx(shell, rel=1e-12)
    r = (3 * state.mass[0] / (4 * math.pi * 150)) ** (1 / 3)
    R = (3 / (4 * math.pi) * (state.mass[0] / 150 + shell / 30)) ** (1 / 3)
    assert state.radius[0] == pytest.approx(r, rel=1e-12)
    assert state.outer_radius[0] == pytest.approx(R, rel=1e-12)


def test_eps_particles_do_not_grow():
    state = ParticleState.empty(16)
    state.add(np.array([[20e-6, 20e-6, 20e-6]]), radius=0.3e-6, mass=1e-17, species=EPS)
    _grow(state)
    assert state.mass[0] == 1e-17 and state.radius[0] == 0.3e-6


def _divide(state, step=100, seed=7, nufeb=False):
    n_het = int(np.count_nonzero(state.live("species") == HET))
    state.ensure_capacity(state.count + 3 * n_het)
    out = bk.divide_and_extract(
        state.positions, state.velocities, state.wall_shear, state.species, state.radius, state.outer_radius,
        state.mass, state.eps_mass, state.ident, state.count, state.next_ident, seed, step, BOX, PERIODIC,
        CELLS.division_diameter_m, CELLS.eps_ratio, CELLS.het_density_kg_m3, CELLS.eps_density_kg_m3, nufeb,
    )
    state.count, state.next_ident = int(out[0]), int(out[1])
    return out[2], out[3]


def test_division_conserves_mass_and_places_daughters_along_one_axis():
    state = _single_cell(1.37e-6)
    state.eps_mass[0] = 1e-18
    state.outer_radius[0] = (3 / (4 * math.pi) * (state.mass[0] / 150 + 1e-18 / 30)) ** (1 / 3)
    state.velocities[0] = [1e-10, 2e-10, 3e-10]
    total_mass, total_shell = state.mass[0], state.eps_mass[0]
    x0 = state.positions[0].copy()
    divisions, extractions = _divide(state)
    assert (divisions, extractions) == (1, 0)
    assert state.count == 2
    assert state.mass[:2].sum() == pytest.approx(total_mass, rel=1e-14)
    assert state.eps_mass[:2].sum() == pytest.approx(total_shell, rel=1e-14)
    split = state.mass[0] / total_mass
    assert 0.4 <= split <= 0.6
    assert state.eps_mass[0] / total_shell == pytest.approx(split, rel=1e-12)
    d_parent = state.positions[0] - x0
    d_child = state.positions[1] - x0
    assert np.linalg.norm(d_parent) == pytest.approx(1.005 * state.outer_radius[0], rel=1e-12)
    assert np.linalg.norm(d_child) == pytest.approx(1.005 * state.outer_radius[1], rel=1e-12)
    u = d_parent / np.linalg.norm(d_parent)
    assert np.dot(u, d_child / np.linalg.norm(d_child)) == pytest.approx(-1.0, abs=1e-12)
    assert np.array_equal(state.velocities[1], state.velocities[0])
    assert state.ident[1] == 1 and state.next_ident == 2


def test_division_directions_uniform_on_sphere_by_default_and_nufeb_quirk_on_request():
    def polar_cosines(nufeb):
        values = []
        for step in range(100, 100 + 100 * 800, 100):
            state = _single_cell(1.37e-6)
            _divide(state, step=step, nufeb=nufeb)
            d = state.positions[0] - state.positions[1]
            values.append(d[2] / np.linalg.norm(d))
        return np.array(values)

    uniform = polar_cosines(False)
    quirk = polar_cosines(True)
    # uniform on the sphere: cos(phi) uniform in [-1, 1], variance 1/3;
    # phi uniform in [0, pi]: cos(phi) has variance 1/2 (more mass near the poles)
    assert np.var(uniform) == pytest.approx(1 / 3, abs=0.04)
    assert np.var(quirk) == pytest.approx(1 / 2, abs=0.04)


def test_extraction_conserves_shell_mass_and_creates_an_eps_particle():
    state = _single_cell(1.0e-6)
    r = state.radius[0]
    R = 1.35 * r
    state.outer_radius[0] = R
    shell = 4 / 3 * math.pi * (R**3 - r**3) * 30
    state.eps_mass[0] = shell
    divisions, extractions = _divide(state)
    assert (divisions, extractions) == (0, 1)
    assert state.species[1] == EPS
    assert state.eps_mass[0] + state.mass[1] == pytest.approx(shell, rel=1e-12)
    kept = state.eps_mass[0] / shell
    assert 0.4 <= kept <= 0.6
    r_e = (3 * state.mass[1] / (4 * math.pi * 30)) ** (1 / 3)
    assert state.radius[1] == pytest.approx(r_e, rel=1e-12) and state.outer_radius[1] == state.radius[1]
    distance = np.linalg.norm(state.positions[1] - state.positions[0])
    assert distance == pytest.approx(1.005 * (r_e + state.outer_radius[0]), rel=1e-12)


def test_division_near_a_wall_is_clamped_inside_the_box():
    for step in range(100, 5000, 100):
        state = ParticleState.empty(16)
        mass = 150 * math.pi / 6 * (1.37e-6) ** 3
        state.add(np.array([[20e-6, 20e-6, 0.7e-6]]), radius=0.685e-6, mass=mass)
        _divide(state, step=step)
        z = state.positions[:2, 2]
        assert np.all(z - state.outer_radius[:2] >= -1e-18)
