"""Cells against a scaffold: the SDF contact force of SPEC section 5 under growth pressure."""

import numpy as np
import pytest

from porofilm.geometry import make_scaffold
from porofilm.scenario import BoxSpec, GridSpec, InoculumSpec, MechanicsParams, RegionsSpec, Scenario, ScaffoldSpec
from porofilm.sim.kernels.scaffold import scaffold_forces
from porofilm.sim.simulation import Simulation

BOX = (20e-6, 20e-6, 20e-6)
MATERIAL = (6e-6, 14e-6)


def test_contact_force_follows_the_sdf_gradient():
    scaffold = make_scaffold("membrane", 2, 0.5, box_m=BOX, material_z_m=MATERIAL)
    # a cell under the slab, away from the holes, overlapping the lower face by 0.1 um
    positions = np.array([[0.5e-6, 0.5e-6, MATERIAL[0] - 0.4e-6]])
    forces = np.zeros((1, 3))
    distance = np.zeros(1)
    spec = scaffold.kernel_spec()
    p = MechanicsParams()
    scaffold_forces(positions, np.zeros((1, 3)), np.array([0.5e-6]), np.array([7.854e-17]), 1, spec.code,
                    spec.params, spec.grid, spec.grid_origin_m, spec.grid_spacing_m, p.wall_stiffness_n_m,
                    p.wall_damping_per_s, forces, distance)
    assert distance[0] == pytest.approx(0.4e-6, rel=1e-9)
    assert forces[0] == pytest.approx([0.0, 0.0, -2000 * 0.1e-6], rel=1e-9, abs=1e-18)


def test_growing_cells_never_sink_into_the_scaffold(constant_field):
    scenario = Scenario(
        name="press", steps=2000, seed=2, box=BoxSpec(*BOX), grid=GridSpec((4, 4, 4)), nutrients=None,
        regions=RegionsSpec((0.0, 6e-6), MATERIAL, (14e-6, 20e-6)),
        inoculum=InoculumSpec(count=120, region_z_m=(0.0, 5e-6)),
        scaffold=ScaffoldSpec(family="spheres", n_unit=2, d_bar=1.0, contact="wall"),
    )
    scaffold = make_scaffold("spheres", 2, 1.0, box_m=BOX, material_z_m=MATERIAL)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)), scaffold=scaffold)
    deepest, typical = [], []
    for stop in range(100, 2001, 100):
        sim.run(until_step=stop)
        s = scaffold.sdf(sim.state.live("positions"))
        overlap = sim.state.live("radius") - s
        deepest.append(overlap.max())
        typical.append(np.quantile(overlap, 0.99))
    assert sim.state.count > 1000
    touching = scaffold.sdf(sim.state.live("positions")) < sim.state.live("radius")
    assert touching.sum() > 20  # the colony is pressed against the spheres
    # no centre ever lies inside solid; a particle squeezed into a throat narrower than itself
    # (touching spheres) overlaps both sides, otherwise overlap is at most one growth step's
    # swelling of a radius, as at the walls
    assert min(scaffold.sdf(sim.state.live("positions"))) > 0
    assert max(deepest) < 0.72e-6
    assert max(typical) < 0.1 * 0.72e-6
