"""Neighbour bookkeeping and the force evaluation of one step, on top of the numba kernels."""

from __future__ import annotations

import numba
import numpy as np

from porofilm.scenario import Scenario
from porofilm.sim.kernels import forces as force_kernels
from porofilm.sim.kernels import neighbors
from porofilm.sim.state import ParticleState


class Mechanics:
    """Owns the cell list and the Verlet list; computes all forces into ``state.forces``.

    The list holds pairs within r_i + r_j + reach, reach = interaction reach + Verlet skin; it is
    rebuilt (and the particles re-sorted by cell) when asked, and whenever some particle moved
    more than half the Verlet skin since the last build. Rebuilds depend on positions only, so a
    resumed run rebuilds exactly where the uninterrupted one did.
    """

    def __init__(self, scenario: Scenario, scaffold_kernel=None):
        self.scenario = scenario
        params = scenario.mechanics
        self.box = np.array(scenario.box.lengths, dtype=np.float64)
        self.periodic = np.array(scenario.box.periodic, dtype=np.bool_)
        self.scaffold_kernel = scaffold_kernel
        self.adhesion_reach = params.neighbour_skin_m if params.adhesion_limited_to_skin else np.inf
        self.offsets = np.zeros(1, dtype=np.int64)
        self.indices = np.zeros(0, dtype=np.uint32)
        self.reference = np.zeros((0, 3))
        self.builds = 0
        self.force_buffers = np.zeros((numba.get_num_threads() - 1, 0, 3))
        self.binding = np.zeros(0)
        self._widest = 28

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
        positions = state.positions if reference is None else reference
        reach = self.interaction_reach(state) + self.scenario.mechanics.verlet_skin_m
        largest = float(state.live("radius").max(initial=0.0))
        n_cells, sizes = neighbors.cell_grid(self.box, 2.0 * largest + reach)
        keys = neighbors.cell_keys(positions, n, sizes, n_cells)
        order = np.argsort(keys, kind="stable")
        if not np.array_equal(order, np.arange(n)):
            if reference is not None:
                raise ValueError("a reference for rebuilding must already be sorted by cell")
            state.reorder(order)
            keys = keys[order]
        starts = neighbors.cell_starts(keys, int(np.prod(n_cells)))
        self.offsets, self.indices = neighbors.build_neighbour_list(
            positions[:n], state.radius[:n], keys, starts, n_cells, self.box, self.periodic, reach,
            width_hint=self._widest + 4,
        )
        self._widest = int(np.diff(self.offsets).max(initial=0))
        self.reference = positions[:n].copy()
        self.builds += 1

    def needs_rebuild(self, state: ParticleState, moved_sq: float) -> bool:
        """Whether the list is stale: the count changed since the build, or ``moved_sq`` (m^2,
        the largest squared displacement since the build, from ``integrate.kick_drift``)
        exceeds (half the Verlet skin)^2."""
        if self.reference.shape[0] != state.count:
            return True
        half_skin = 0.5 * self.scenario.mechanics.verlet_skin_m
        return moved_sq > half_skin * half_skin

    def compute_forces(self, state: ParticleState, update_history: bool) -> None:
        """Contact, adhesion, walls, anchoring, drag and scaffold contact into state.forces."""
        params = self.scenario.mechanics
        n = state.count
        if self.force_buffers.shape[1] < n:
            self.force_buffers = np.zeros((self.force_buffers.shape[0], state.capacity, 3))
            self.binding = np.zeros(state.capacity)
        force_kernels.binding_masses(state.species, state.mass, state.eps_mass, n, self.binding)
        force_kernels.particle_forces(
            state.positions, state.velocities, state.radius, state.outer_radius, state.mass,
            self.binding, self.offsets, self.indices, n, self.box, self.periodic,
            params.contact_stiffness_n_m, params.contact_damping_per_s, params.adhesion_stiffness_per_s2,
            self.adhesion_reach, params.wall_stiffness_n_m, params.wall_damping_per_s,
            params.wall_tangential_stiffness_n_m, params.wall_friction, self.scenario.integration.dt_s,
            update_history, params.anchor_stiffness, params.drag_kg_s, state.wall_shear, state.forces,
            self.force_buffers,
        )
        if self.scaffold_kernel is not None:
            self.scaffold_kernel(state)
