"""Neighbour bookkeeping and the force evaluation of one step, on top of the numba kernels."""

from __future__ import annotations

import numba
import numpy as np

from porofilm.scenario import Scenario
from porofilm.sim.kernels import forces as force_kernels
from porofilm.sim.kernels import integrate
from porofilm.sim.kernels import neighbors
from porofilm.sim.kernels.twin import kernel_for
from porofilm.sim.state import ParticleState


def largest_radii_at_start(scenario: Scenario) -> tuple[float, float]:
    """(HET, EPS) largest radius (m) when a run starts: its inoculum's cells, and no EPS."""
    return 0.5 * scenario.cells.initial_diameter_m, 0.0


class Mechanics:
    """Owns the cell list and the Verlet list; computes all forces into ``state.forces``.

    The list holds pairs within r_i + r_j + reach, reach = interaction reach + Verlet skin, less
    those farther than a Verlet skin beyond where their contact and adhesion end
    (``neighbors.ListPruning``: in a colony about half the pairs); where few of those act
    at the build, the force pass tests each pair before computing it (``skip_idle_pairs``,
    ``forces.SKIP_IDLE_BELOW``; the same forces either way). It is rebuilt (and
    the particles re-sorted by cell) when asked, and whenever some particle moved more than half
    the Verlet skin since the last build. Rebuilds depend on positions only, so a resumed run
    rebuilds exactly where the uninterrupted one did. The binding EPS masses of the adhesion law
    are computed at each build: masses change only in the biology step, which the run loop
    always follows with a build. While ``cells_bind_with_mass`` is set (the run loop sets it
    before a run's first biology step, ``MechanicsParams.shell_starts_as_mass``) every particle
    binds with its own mass.

    Displacements are measured only once they could matter: the kick caps every speed, so the
    steps since the build times the displacement cap bound every particle's displacement, and
    while that bound (with this step) stays within half the skin, no particle can have left it.
    The same bound over the steps since the last force evaluation tells the force pass which
    particles may have just left a wall (the others' wall history is zero). Both assume
    that between builds positions change only through :meth:`kick_drift`, as in the run loop,
    where the biology step, which moves and grows particles, is always followed by a build.
    The decisions are those of measuring and reading everything at every step (tested).
    """

    def __init__(self, scenario: Scenario, scaffold_kernel=None):
        self.scenario = scenario
        params = scenario.mechanics
        self.box = np.array(scenario.box.lengths, dtype=np.float64)
        self.periodic = np.array(scenario.box.periodic, dtype=np.bool_)
        self.scaffold_kernel = scaffold_kernel
        self.adhesion_cutoff = self.adhesion_cutoffs(scenario)
        self.offsets = np.zeros(1, dtype=np.int64)
        self.indices = np.zeros(0, dtype=np.uint32)
        self.reference = np.zeros((0, 3))
        self.builds = 0
        self.list_cutoff = np.inf
        self.travel_bound = np.inf
        self._stale = 1
        self._travel_since_forces = np.inf
        self.force_spill = np.zeros((0, 3))
        self.block_rows = 1
        self.block_high = np.zeros(0, dtype=np.int64)
        self.block_base = np.zeros(0, dtype=np.int64)
        self.binding = np.zeros(0)
        self.cells_bind_with_mass = False
        self.skip_idle_pairs = False
        self.list_builder = neighbors.NeighbourListBuilder()
        self._kernel_threads = 1

    @staticmethod
    def adhesion_cutoffs(scenario: Scenario) -> np.ndarray:
        """Centre distance (m) beyond which a pair does not adhere, per species pair (HET 0,
        EPS 1): (2, 2).

        NUFEB's fix epsadh takes its pairs from a half list whose cutoff is per type pair,
        maxrad_i + maxrad_j + skin, with maxrad a type's largest radius when the run starts,
        fixed for the run, and no skin where both are 0. An inoculum of cells of one diameter
        and no EPS gives HET-HET 2 r_0 + skin, HET-EPS r_0 + skin, EPS-EPS none. Without the
        limit (``adhesion_limited_to_skin`` false) every cutoff is 1 m.
        """
        params = scenario.mechanics
        if not params.adhesion_limited_to_skin:
            return np.ones((2, 2))
        het, eps = largest_radii_at_start(scenario)
        skin = params.neighbour_skin_m
        return np.array([[2.0 * het + skin, het + eps + skin], [het + eps + skin, 2.0 * eps + skin if eps else 0.0]])

    def interaction_reach(self, state: ParticleState) -> float:
        """Beyond r_i + r_j, the largest centre distance at which a pair can interact (m)."""
        params = self.scenario.mechanics
        if params.adhesion_limited_to_skin or params.adhesion_stiffness_per_s2 == 0.0:
            return params.neighbour_skin_m
        return 4.0 * float(state.live("outer_radius").max(initial=0.0))

    def rebuild(self, state: ParticleState, reference: np.ndarray | None = None) -> None:
        """Sort particles by cell and rebuild the Verlet list.

        ``reference`` (count, 3): positions to build from instead of the current ones; a resumed
        run passes the positions of the last build so that it gets the very same list.
        """
        n = state.count
        # the run sets its kernel threads before each build (cpu.KernelThreads.adapt)
        self._kernel_threads = numba.get_num_threads()
        positions = state.positions if reference is None else reference
        reach = self.interaction_reach(state) + self.scenario.mechanics.verlet_skin_m
        largest = float(state.live("radius").max(initial=0.0))
        self.list_cutoff = 2.0 * largest + reach
        n_cells, sizes = neighbors.cell_grid(self.box, self.list_cutoff)
        keys = neighbors.cell_keys(positions, n, sizes, n_cells)
        order = np.argsort(keys, kind="stable")
        if not np.array_equal(order, np.arange(n)):
            if reference is not None:
                raise ValueError("a reference for rebuilding must already be sorted by cell")
            state.reorder(order)
            keys = keys[order]
        starts = neighbors.cell_starts(keys, int(np.prod(n_cells)))
        pruning = neighbors.ListPruning(
            state.species, state.outer_radius, self.adhesion_cutoff, self.scenario.mechanics.verlet_skin_m
        )
        self.offsets, self.indices = self.list_builder.build(
            positions[:n], state.radius[:n], starts, n_cells, self.box, self.periodic, reach, pruning
        )
        acting = self.list_builder.acting_pairs
        self.skip_idle_pairs = acting < force_kernels.SKIP_IDLE_BELOW * self.indices.shape[0]
        if self.binding.shape[0] < n:
            self.binding = np.zeros(state.capacity)
        binding_masses = kernel_for(force_kernels.binding_masses, self._kernel_threads)
        binding_masses(state.species, state.mass, state.eps_mass, n, self.binding)
        if self.cells_bind_with_mass:
            self.binding[:n] = state.mass[:n]
        self.reference = positions[:n].copy()
        if self.scaffold_kernel is not None:
            self.scaffold_kernel.rebuild(state, self.reference, self._kernel_threads)
        self._lay_out_force_blocks(n)
        # a resumed run has moved since its reference, by an unknown amount
        self.travel_bound = 0.0 if reference is None else np.inf
        self._stale = 0
        self._travel_since_forces = np.inf
        self.builds += 1

    def _lay_out_force_blocks(self, n: int) -> None:
        """The force pass's blocks for the new list (``forces.block_layout``) and the spill
        rows they need, grown when short (none with a single block: it writes the forces)."""
        blocks, self.block_rows = force_kernels.block_layout(n)
        self.block_high = np.zeros(blocks, dtype=np.int64)
        self.block_base = np.zeros(blocks, dtype=np.int64)
        extents = kernel_for(force_kernels.block_extents, self._kernel_threads)
        rows = extents(self.offsets, self.indices, n, self.block_rows, self.block_high, self.block_base)
        if self.force_spill.shape[0] < rows:
            self.force_spill = np.zeros((int(1.5 * rows), 3))

    def kick_drift(self, state: ParticleState, half_dt: float, dt: float, speed_limit: float) -> int:
        """The first half kick and the drift (``integrate.kick_drift``); returns the number of
        bad particles (not finite, or through a wall)."""
        half_skin = 0.5 * self.scenario.mechanics.verlet_skin_m
        measure = self.travel_bound + speed_limit * dt > half_skin
        kernel = kernel_for(integrate.kick_drift, self._kernel_threads)
        bad, stale = kernel(
            state.positions, state.velocities, state.forces, state.mass, self.reference, state.count,
            half_dt, dt, speed_limit, self.box, self.periodic, measure, half_skin,
        )
        # the kick caps every speed; the margin covers the round-off of the cap and of x += dt v
        travel = (1.0 + 1e-9) * dt * speed_limit
        self.travel_bound += travel
        self._travel_since_forces += travel
        self._stale = int(stale)  # 0 when not measured: the bound rules a rebuild out
        return int(bad)

    def half_kick(self, state: ParticleState, half_dt: float, speed_limit: float) -> None:
        """The closing half kick of a step (``integrate.half_kick``)."""
        kernel = kernel_for(integrate.half_kick, self._kernel_threads)
        kernel(state.velocities, state.forces, state.mass, state.count, half_dt, speed_limit)

    def needs_rebuild(self, state: ParticleState) -> bool:
        """Whether the list is stale: the count changed since the build, or after the last
        :meth:`kick_drift` some particle is more than half the Verlet skin from where it was at
        the build."""
        if self.reference.shape[0] != state.count:
            return True
        return self._stale > 0

    def compute_forces(self, state: ParticleState, update_history: bool) -> None:
        """Contact, adhesion, walls, anchoring, drag and scaffold contact into state.forces."""
        params = self.scenario.mechanics
        n = state.count
        kernel = kernel_for(force_kernels.particle_forces, self._kernel_threads)
        kernel(
            state.positions, state.velocities, state.radius, state.outer_radius, state.mass,
            self.binding, self.offsets, self.indices, n, self.box, self.periodic, self.list_cutoff,
            params.contact_stiffness_n_m, params.contact_damping_per_s, params.adhesion_stiffness_per_s2,
            params.wall_stiffness_n_m, params.wall_damping_per_s,
            params.wall_tangential_stiffness_n_m, params.wall_friction, self.scenario.integration.dt_s,
            update_history, self._travel_since_forces, params.anchor_stiffness, params.drag_kg_s,
            self.skip_idle_pairs, state.wall_shear, state.forces, self.force_spill, self.block_rows, self.block_high,
            self.block_base,
        )
        self._travel_since_forces = 0.0
        if self.scaffold_kernel is not None:
            self.scaffold_kernel(state, self.binding)
