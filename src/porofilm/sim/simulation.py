"""The run loop, in the order of SPEC section 6, with outputs, checkpoints and resume.

One step s = 1, 2, ...:
  1. half kick v += dt/2 f/m, cap |v| (velocity Verlet with a displacement limit);
  2. drift x += dt v (periodic axes wrapped; a particle through a wall or a NaN stops the run);
  3. on biology steps (s % biology_every == 0): division, EPS extraction, nutrient solve, growth;
     particles that division or extraction placed deep inside scaffold solid are moved out;
  4. neighbour list rebuilt after biology or when a particle moved half the Verlet skin;
  5. forces: contact and adhesion, walls, anchoring, drag, scaffold contact;
  6. half kick and cap again;
  7. on biology steps: a time-series row; at their cadences a z-profile, a snapshot, a checkpoint.
Step 0 computes the initial forces only (no growth at step 0).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from porofilm.cpu import KernelThreads, usable_threads
from porofilm.errors import SimulationError
from porofilm.families import is_family
from porofilm.observe.table import CsvTable
from porofilm.observe.vtk_points import write_vtp
from porofilm.scenario import Scenario, scenario_from_json
from porofilm.sim.biology import Biology
from porofilm.sim.checkpoint import Checkpoint, read_checkpoint, scenario_to_json, write_checkpoint
from porofilm.sim.mechanics import Mechanics
from porofilm.sim.observables import PROFILE_COLUMNS, TIMESERIES_COLUMNS, population_row, profile_rows
from porofilm.sim.scaffold_build import scaffold_for
from porofilm.sim.state import ParticleState
from porofilm.validation import check_int_range

CHECKPOINT_NAME = "checkpoint.h5"

ProgressCallback = Callable[[int, int, int], None]
"""progress(step, particles, particle_steps so far), called after every biology step."""


@dataclass(frozen=True)
class RunSummary:
    """The end of a run: counts, the objective, cost."""

    steps: int
    seed: int
    n_het: int
    n_eps: int
    n_bio: int
    wall_s: float
    particle_steps: int
    out_dir: str | None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def seed_inoculum(scenario: Scenario) -> ParticleState:
    """The initial HET cells: the explicit list, or ``count`` cells at random (seeded)."""
    cells = scenario.cells
    radius = cells.initial_diameter_m / 2
    inoculum = scenario.inoculum
    lx, ly, lz = scenario.box.lengths
    positions = [np.asarray(inoculum.cells, dtype=float).reshape(-1, 3)]
    if inoculum.count:
        rng = np.random.default_rng(np.random.SeedSequence([scenario.seed, 0x1A0C]))
        low, high = inoculum.region_z_m
        z = np.clip(rng.uniform(low, high, inoculum.count), radius, lz - radius)
        xy_low = [0.0 if p else radius for p in scenario.box.periodic[:2]]
        x = rng.uniform(xy_low[0], lx - xy_low[0], inoculum.count)
        y = rng.uniform(xy_low[1], ly - xy_low[1], inoculum.count)
        positions.append(np.column_stack([x, y, z]))
    positions = np.concatenate(positions)
    state = ParticleState.empty(max(4 * len(positions), 1024))
    state.add(positions, radius=radius, mass=cells.initial_mass_kg)
    return state


def default_nutrient_field(scenario: Scenario, solid_mask: np.ndarray | None):
    """The scenario's nutrient field on its grid."""
    from porofilm.nutrients import NutrientGrid, make_nutrient_field

    grid = NutrientGrid(shape=tuple(scenario.grid.shape), spacing_m=scenario.grid_spacing_m)
    return make_nutrient_field(scenario.nutrients, grid, scenario.growth, solid=solid_mask)


class Simulation:
    """A biofilm simulation of one scenario, optionally writing its outputs to ``out_dir``.

    ``scaffold``: the porous solid; None builds the one the scenario's ``[scaffold]`` table
    names (none for family "none"). ``nutrient_field`` and ``state``: None start the scenario's
    own (its nutrient mode on its grid, its inoculum).

    ``threads``: numba threads for its kernels, 1..cores; None chooses them from the particle
    count at every list rebuild, up to the calling thread's numba thread count (see
    :class:`porofilm.cpu.KernelThreads`). The trajectory is the same on any thread count; the
    setting is recorded in the checkpoint for a resumed run.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        out_dir: Path | None = None,
        nutrient_field=None,
        scaffold=None,
        state: ParticleState | None = None,
        threads: int | None = None,
    ):
        self.scenario = scenario
        self.threads = None if threads is None else check_int_range("threads", threads, 1, usable_threads())
        if scaffold is None:
            scaffold = scaffold_for(scenario)
        self.scaffold = scaffold
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.state = state if state is not None else seed_inoculum(scenario)
        if nutrient_field is None:
            solid = None
            if scaffold is not None:
                solid = scaffold.solid_mask(tuple(scenario.grid.shape), scenario.grid_spacing_m)
            nutrient_field = default_nutrient_field(scenario, solid)
        self.field = nutrient_field
        self.mechanics = Mechanics(scenario, scaffold_kernel=self._scaffold_kernel(scenario, scaffold))
        self.biology = Biology(scenario, nutrient_field, self._scaffold_cells(scenario, scaffold))
        self.step = 0
        self.particle_steps = 0
        self.wall_s = 0.0
        self.timings = {"mechanics": 0.0, "biology": 0.0, "nutrients": 0.0, "output": 0.0}
        self._last_bio = None
        self.last_row: dict | None = None
        self._tables = None
        if self.out_dir is not None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            (self.out_dir / "snapshots").mkdir(exist_ok=True)
            self._tables = (
                CsvTable(self.out_dir / "timeseries.csv", TIMESERIES_COLUMNS),
                CsvTable(self.out_dir / "zprofile.csv", PROFILE_COLUMNS),
            )

    @staticmethod
    def _scaffold_cells(scenario: Scenario, scaffold):
        if scaffold is None or not scenario.scaffold.rigid_particles:
            return None
        from porofilm.sim.scaffold_contact import scaffold_sphere_cells, scaffold_sphere_lattice

        return scaffold_sphere_cells(scaffold_sphere_lattice(scaffold, scenario), scenario)

    @staticmethod
    def _scaffold_kernel(scenario: Scenario, scaffold):
        if scaffold is None:
            return None
        from porofilm.sim.scaffold_contact import ScaffoldContact

        return ScaffoldContact(scaffold, scenario)

    def _setup_mechanics(self) -> None:
        if self.mechanics.reference.shape[0] != self.state.count:
            self.mechanics.rebuild(self.state)
        self.mechanics.compute_forces(self.state, update_history=False)

    # ---- the loop -------------------------------------------------------------------------
    def run(self, until_step: int | None = None, progress: ProgressCallback | None = None) -> RunSummary:
        """Advance to ``until_step`` (default: the scenario's steps) and return the summary.

        The kernels run on the run's thread setting (``threads``; None: chosen from the
        particle count, :class:`porofilm.cpu.KernelThreads`) and the calling thread's numba
        thread count is restored afterwards.
        """
        with KernelThreads(self.threads) as threads:
            return self._advance(until_step, progress, threads)

    def _advance(self, until_step: int | None, progress: ProgressCallback | None, threads: KernelThreads) -> RunSummary:
        target = self.scenario.steps if until_step is None else int(until_step)
        integration = self.scenario.integration
        dt = integration.dt_s
        half_dt = 0.5 * dt
        limit = integration.speed_limit_m_s
        state = self.state
        mechanics = self.mechanics
        box = mechanics.box
        started = time.perf_counter()
        threads.adapt(state.count)
        mechanics.cells_bind_with_mass = (
            self.scenario.mechanics.shell_starts_as_mass and self.step < integration.biology_every
        )
        if self.step == 0:
            self._setup_mechanics()
            if self._tables is not None and not self._tables[0].read():
                self._record(0)
        while self.step < target:
            s = self.step + 1
            tick = time.perf_counter()
            bad = mechanics.kick_drift(state, half_dt, dt, limit)
            if bad:
                self._fail(s)
            self.timings["mechanics"] += time.perf_counter() - tick
            biology_step = s % integration.biology_every == 0
            if biology_step:
                tick = time.perf_counter()
                solving = self.biology.nutrient_seconds
                self._last_bio = self.biology.step(state, s)
                mechanics.cells_bind_with_mass = False
                if mechanics.scaffold_kernel is not None:
                    mechanics.scaffold_kernel.project_out(state, box)
                solved = self.biology.nutrient_seconds - solving
                self.timings["nutrients"] += solved
                self.timings["biology"] += time.perf_counter() - tick - solved
            tick = time.perf_counter()
            if biology_step or mechanics.needs_rebuild(state):
                threads.adapt(state.count)
                mechanics.rebuild(state)
            mechanics.compute_forces(state, update_history=True)
            mechanics.half_kick(state, half_dt, limit)
            self.timings["mechanics"] += time.perf_counter() - tick
            self.step = s
            self.particle_steps += state.count
            if biology_step or s == target:
                tick = time.perf_counter()
                self._record(s)
                self.timings["output"] += time.perf_counter() - tick
                if progress is not None:
                    progress(s, state.count, self.particle_steps)
        self.wall_s += time.perf_counter() - started
        if self.out_dir is not None:
            self.write_checkpoint()
            summary = self.summary()
            (self.out_dir / "summary.json").write_text(json.dumps(summary.to_dict() | self._summary_extra(), indent=2))
        return self.summary()

    def _fail(self, step: int) -> None:
        positions = self.state.live("positions")
        lengths = self.mechanics.box
        outside = ~np.isfinite(positions).all(axis=1) | (positions < 0).any(axis=1) | (positions > lengths).any(axis=1)
        rows = np.flatnonzero(outside)[:5]
        details = "; ".join(
            f"particle id {int(self.state.ident[i])} at {positions[i].tolist()} m (radius {self.state.radius[i]:.3g} m)"
            for i in rows
        )
        raise SimulationError(
            f"step {step}: {int(outside.sum())} particle(s) left the box through a wall or became NaN: {details}. "
            "Check the time step, the stiffnesses and the displacement limit."
        )

    # ---- observables and files -------------------------------------------------------------
    def _record(self, step: int) -> None:
        output = self.scenario.output
        if step % self.scenario.integration.biology_every == 0 or step == 0:
            row = population_row(self.state, self.field, self.scenario, step, self._last_bio)
            if self._tables is not None:
                self._tables[0].append([row])
            self.last_row = row
        if self.out_dir is None:
            return
        if output.profile_every and step % output.profile_every == 0:
            self._tables[1].append(profile_rows(self.state, self.scenario, step))
        if output.snapshot_every and step % output.snapshot_every == 0:
            self.write_snapshot(step)
        if output.checkpoint_every and step % output.checkpoint_every == 0 and step > 0:
            self.write_checkpoint()

    def write_snapshot(self, step: int) -> Path:
        """Particles at this step as snapshots/particles_<step>.vtp (ParaView)."""
        state = self.state
        path = self.out_dir / "snapshots" / f"particles_{step:07d}.vtp"
        write_vtp(
            path,
            state.live("positions"),
            {
                "radius_m": state.live("radius"),
                "outer_radius_m": state.live("outer_radius"),
                "species": state.live("species"),
                "mass_kg": state.live("mass"),
                "eps_mass_kg": state.live("eps_mass"),
                "id": state.live("ident"),
            },
        )
        return path

    def write_checkpoint(self) -> None:
        """The full state at the current step into out_dir/checkpoint.h5."""
        nutrient_state = dict(self.field.state())
        nutrient_state["__neighbour_reference__"] = self.mechanics.reference
        write_checkpoint(
            self.out_dir / CHECKPOINT_NAME,
            Checkpoint(
                step=self.step,
                particles=self.state,
                nutrient_state=nutrient_state,
                scenario_json=scenario_to_json(self.scenario),
                particle_steps=self.particle_steps,
                wall_s=self.wall_s,
                threads=self.threads or 0,
            ),
        )

    def summary(self) -> RunSummary:
        n_het, n_eps = self.state.counts()
        low, high = self.scenario.regions.objective_z_m
        z = self.state.live("positions")[:, 2]
        n_bio = int(np.count_nonzero((z >= low) & (z <= high)))
        return RunSummary(
            steps=self.step, seed=self.scenario.seed, n_het=n_het, n_eps=n_eps, n_bio=n_bio,
            wall_s=self.wall_s, particle_steps=self.particle_steps,
            out_dir=str(self.out_dir) if self.out_dir else None,
        )

    def _summary_extra(self) -> dict:
        extra = {"scenario": self.scenario.name, "timings_s": dict(self.timings)}
        scaffold = self.scenario.scaffold
        extra.update(family=scaffold.family if scaffold.family != "none" else "unconfined")
        if is_family(scaffold.family):
            extra.update(n_unit=scaffold.n_unit, d_bar=scaffold.d_bar)
        if self.scaffold is not None and hasattr(self.scaffold, "describe"):
            extra["scaffold"] = self.scaffold.describe()
        return extra

    # ---- resume ------------------------------------------------------------------------------
    @classmethod
    def resume(cls, out_dir: Path, *, nutrient_field=None, scaffold=None, threads: int | None = None) -> Simulation:
        """Continue the run whose files are in ``out_dir`` from its last checkpoint.

        ``scaffold``: None builds it again from the scenario.
        ``threads``: None keeps the run's recorded thread setting (a fixed count beyond this
        machine's cores becomes all of them); a count replaces it. The particles follow the
        same path on any thread count.
        """
        out_dir = Path(out_dir)
        checkpoint = read_checkpoint(out_dir / CHECKPOINT_NAME)
        scenario = scenario_from_json(checkpoint.scenario_json)
        if threads is None and checkpoint.threads > 0:
            threads = min(checkpoint.threads, usable_threads())
        simulation = cls(scenario, out_dir=out_dir, nutrient_field=nutrient_field, scaffold=scaffold,
                         state=checkpoint.particles, threads=threads)
        reference = checkpoint.nutrient_state.pop("__neighbour_reference__")
        simulation.field.restore(checkpoint.nutrient_state)
        simulation.step = checkpoint.step
        simulation.particle_steps = checkpoint.particle_steps
        simulation.wall_s = checkpoint.wall_s
        simulation.mechanics.rebuild(simulation.state, reference=reference)
        for table in simulation._tables:
            table.truncate_after(checkpoint.step)
        return simulation
