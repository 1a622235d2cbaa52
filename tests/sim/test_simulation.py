"""The run loop: displacement cap, walls, reproducibility, checkpoints and resume."""

import numpy as np
import pytest

from porofilm.errors import SimulationError
from porofilm.scenario import BoxSpec, GridSpec, InoculumSpec, OutputParams, RegionsSpec, Scenario
from porofilm.sim.mechanics import Mechanics
from porofilm.sim.simulation import Simulation


def small_scenario(steps=600, seed=5, count=60, output=OutputParams(), **changes):
    return Scenario(
        name="small", steps=steps, seed=seed, box=BoxSpec(20e-6, 20e-6, 20e-6),
        inoculum=InoculumSpec(count=count, region_z_m=(0.0, 3e-6)), grid=GridSpec((4, 4, 4)),
        regions=RegionsSpec((0.0, 5e-6), (5e-6, 15e-6), (15e-6, 20e-6)),
        nutrients=None, output=output, **changes,
    )


def test_every_particle_moves_at_most_the_displacement_limit_per_step(constant_field):
    scenario = small_scenario(steps=350)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    sim.run(until_step=320)
    before = sim.state.live("positions").copy()
    ident = sim.state.live("ident").copy()
    sim.run(until_step=321)  # not a biology step: no new particles, maybe a re-sort
    order = np.argsort(sim.state.live("ident"))
    after = sim.state.live("positions")[order]
    before = before[np.argsort(ident)]
    step = np.abs(after - before)
    step = np.minimum(step, 20e-6 - step)  # periodic wrap in x and y
    moved = np.linalg.norm(step, axis=1)
    assert moved.max() <= 1e-8 * (1 + 1e-9)
    # the kick always saturates the cap for particles under a net force (SPEC 6)
    assert np.mean(np.isclose(moved, 1e-8, rtol=1e-6)) > 0.5


def test_same_seed_same_run_and_different_seed_different_run(constant_field):
    runs = []
    for seed in (5, 5, 6):
        sim = Simulation(small_scenario(seed=seed), nutrient_field=constant_field((4, 4, 4)))
        sim.run()
        runs.append(sim.state.to_arrays())
    assert all(np.array_equal(runs[0][k], runs[1][k]) for k in runs[0])
    assert not np.array_equal(runs[0]["positions"], runs[2]["positions"])


def test_displacement_bounds_change_nothing(constant_field, monkeypatch):
    """Skipping displacement measurements, and the wall history of particles far from a wall,
    while the bounds allow it gives the run of measuring and reading everything every step."""
    scenario = small_scenario(steps=1200, count=100)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    sim.run()
    bounded = sim.state.to_arrays(), sim.mechanics.builds
    assert bounded[1] > 2 * 1200 // scenario.integration.biology_every  # the skin triggered builds
    kick_drift, compute_forces = Mechanics.kick_drift, Mechanics.compute_forces

    def measuring_kick_drift(self, *args):
        self.travel_bound = np.inf
        return kick_drift(self, *args)

    def reading_compute_forces(self, *args, **kwargs):
        self._travel_since_forces = np.inf
        return compute_forces(self, *args, **kwargs)

    monkeypatch.setattr(Mechanics, "kick_drift", measuring_kick_drift)
    monkeypatch.setattr(Mechanics, "compute_forces", reading_compute_forces)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    sim.run()
    assert sim.mechanics.builds == bounded[1]
    assert all(np.array_equal(bounded[0][k], v) for k, v in sim.state.to_arrays().items())
    # the run ends with particles on a wall, so the history springs were in use
    assert np.count_nonzero(bounded[0]["wall_shear"]) > 0


def test_cells_pressed_against_walls_never_cross_them(constant_field):
    scenario = small_scenario(steps=1500, count=150)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    lowest = []
    for stop in range(100, 1501, 100):
        sim.run(until_step=stop)
        z = sim.state.live("positions")[:, 2]
        lowest.append((z - sim.state.live("radius")).min())
    assert sim.state.count > 600  # crowded against the bottom wall
    # centres stay inside; an overlap comes only from one growth step's swelling (r x 1.2^(1/3))
    # and is pushed out again, so it stays below a tenth of the largest radius
    assert min(lowest) > -0.1 * 0.72e-6
    assert sim.state.live("positions")[:, 2].min() > 0


def test_blow_up_is_reported_not_silent(constant_field):
    scenario = small_scenario(steps=10)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    sim.state.velocities[0] = [0.0, 0.0, np.nan]
    sim.state.forces[0] = [0.0, 0.0, np.nan]
    with pytest.raises(SimulationError, match="left the box through a wall or became NaN"):
        sim.run()


def test_resume_from_checkpoint_is_bit_identical(tmp_path, constant_field):
    output = OutputParams(profile_every=200, snapshot_every=400, checkpoint_every=300)
    scenario = small_scenario(steps=700, output=output)
    whole = Simulation(scenario, out_dir=tmp_path / "whole", nutrient_field=constant_field((4, 4, 4)))
    whole.run()
    part = Simulation(scenario, out_dir=tmp_path / "part", nutrient_field=constant_field((4, 4, 4)))
    part.run(until_step=450)  # "interrupted" after the checkpoint at step 300
    resumed = Simulation.resume(tmp_path / "part", nutrient_field=constant_field((4, 4, 4)))
    assert resumed.step == 450
    resumed.run()
    a, b = whole.state.to_arrays(), resumed.state.to_arrays()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    rows_whole = (tmp_path / "whole" / "timeseries.csv").read_text()
    rows_part = (tmp_path / "part" / "timeseries.csv").read_text()
    assert rows_whole == rows_part
    assert (tmp_path / "whole" / "zprofile.csv").read_text() == (tmp_path / "part" / "zprofile.csv").read_text()
    assert (tmp_path / "part" / "snapshots" / "particles_0000400.vtp").exists()


def test_a_simulation_builds_the_scaffold_its_scenario_names(constant_field):
    from porofilm.geometry import Membrane
    from porofilm.scenario import ScaffoldSpec

    scenario = small_scenario(scaffold=ScaffoldSpec(family="membrane", n_unit=4, d_bar=0.3, contact="wall"))
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    assert isinstance(sim.scaffold, Membrane)
    assert (sim.scaffold.n_unit, sim.scaffold.d_bar) == (4, 0.3)
    assert sim.scaffold.box_m == scenario.box.lengths
    assert sim.scaffold.material_z_m == scenario.regions.material_z_m
    assert sim.mechanics.scaffold_kernel is not None
    assert Simulation(small_scenario(), nutrient_field=constant_field((4, 4, 4))).scaffold is None


def test_resuming_a_run_whose_tables_have_another_header_is_refused(tmp_path, constant_field):
    from porofilm.errors import InputError

    scenario = small_scenario(steps=200, output=OutputParams(checkpoint_every=100))
    Simulation(scenario, out_dir=tmp_path / "run", nutrient_field=constant_field((4, 4, 4))).run()
    table = tmp_path / "run" / "timeseries.csv"
    header, *rows = table.read_text().splitlines()
    table.write_text("\n".join([header.replace("mean_o2,", ""), *rows]) + "\n")  # an older layout
    with pytest.raises(InputError, match="timeseries.csv") as refused:
        Simulation.resume(tmp_path / "run", nutrient_field=constant_field((4, 4, 4)))
    assert "another version" in str(refused.value)


def test_cells_bind_with_their_whole_mass_until_the_first_biology_step(constant_field):
    """NUFEB v1 starts a run with every outer mass equal to the mass (AtomVecBio::init): until
    the first biology step a HET adheres and anchors with its whole mass, then with its shell."""
    import dataclasses

    scenario = small_scenario(steps=200)
    sim = Simulation(scenario, nutrient_field=constant_field((4, 4, 4)))
    sim.run(until_step=99)
    n = sim.state.count
    np.testing.assert_array_equal(sim.mechanics.binding[:n], sim.state.mass[:n])
    assert sim.state.live("eps_mass").max() == 0.0
    bound = sim.state.to_arrays()
    sim.run(until_step=101)
    n = sim.state.count
    shells = sim.state.live("eps_mass")
    assert np.all(sim.mechanics.binding[:n] == shells) and shells.max() < 0.1 * sim.state.live("mass").min()

    without = dataclasses.replace(scenario, mechanics=dataclasses.replace(scenario.mechanics, shell_starts_as_mass=False))
    plain = Simulation(without, nutrient_field=constant_field((4, 4, 4)))
    plain.run(until_step=99)
    assert plain.mechanics.binding[: plain.state.count].max() == 0.0
    # the whole-mass binding moved cells that an empty shell leaves alone
    unbound = plain.state.to_arrays()
    order, plain_order = np.argsort(bound["ident"]), np.argsort(unbound["ident"])
    moved = np.linalg.norm(bound["positions"][order] - unbound["positions"][plain_order], axis=1)
    assert moved.max() > 1e-7
