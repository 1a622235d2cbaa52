"""Binds a scaffold's kernel record to the scaffold contact law of a scenario for the run loop."""

from __future__ import annotations

import numpy as np

from porofilm.scenario import Scenario
from porofilm.sim.kernels.neighbors import close_block_gaps, fill_in_blocks
from porofilm.sim.kernels.scaffold import (
    lattice_candidates,
    lattice_columns,
    listed_lattice_scaffold_forces,
    project_out_of_solid,
    rigid_particle_scaffold_forces,
    scaffold_forces,
)
from porofilm.sim.kernels.twin import kernel_for
from porofilm.sim.mechanics import largest_radii_at_start
from porofilm.sim.state import ParticleState


class ScaffoldContact:
    """Adds scaffold contact forces with the scenario's law (``[scaffold] contact``); under the
    SDF laws keeps the last signed distance of every particle (m)."""

    def __init__(self, scaffold, scenario: Scenario):
        spec = scaffold.kernel_spec()
        self.code = int(spec.code)
        self.params = np.ascontiguousarray(spec.params, dtype=np.float64)
        self.grid = np.ascontiguousarray(spec.grid, dtype=np.float64)
        self.origin = np.ascontiguousarray(spec.grid_origin_m, dtype=np.float64)
        self.spacing = float(spec.grid_spacing_m)
        self.law = scenario.scaffold.contact
        self.mechanics = scenario.mechanics
        self.spheres = scenario.scaffold
        self.box = np.array(scenario.box.lengths, dtype=np.float64)
        self.periodic = np.array(scenario.box.periodic, dtype=np.bool_)
        self.layer_depth_m = self.spheres.outer_layer_depth_fraction * self.spheres.particle_spacing_m
        sphere_radius = 0.5 * self.spheres.particle_diameter_m
        if self.mechanics.adhesion_limited_to_skin:
            self.adhesion_cutoff = adhesion_cutoffs(
                *largest_radii_at_start(scenario), sphere_radius, self.mechanics.neighbour_skin_m
            )
        else:
            self.adhesion_cutoff = np.full(2, np.inf)
        self.lattice = None
        self.lattice_columns = None
        self.lattice_slab = np.zeros(2)
        if self.law == "nufeb":
            self.lattice = scaffold_sphere_lattice(scaffold, scenario)
            self.lattice_columns = lattice_columns(self.lattice)
            h = self.spheres.particle_spacing_m
            layers = np.flatnonzero(self.lattice.any(axis=(0, 1)))
            radius = 0.5 * self.spheres.particle_diameter_m
            if layers.size:
                self.lattice_slab = np.array([(layers[0] + 0.5) * h - radius, (layers[-1] + 0.5) * h + radius])
            else:
                self.lattice_slab = np.array([np.inf, -np.inf])
        self.signed_distance = np.zeros(0)
        self.candidate_starts = np.zeros(1, dtype=np.int64)
        self.candidate_points = np.zeros((0, 4))
        self._candidate_counts = np.zeros(0, dtype=np.int64)
        self._points_per_particle = 1.0
        self.reference = np.zeros((0, 3))
        self._kernel_threads = 1

    def rebuild(self, state: ParticleState, reference: np.ndarray, kernel_threads: int) -> None:
        """At a neighbour-list build: list, for the sphere-by-sphere law, the lattice points each
        particle may meet before the next build and those it adheres to until then
        (``kernels.scaffold.lattice_candidates``, from ``reference`` (count, 3) m, the positions
        of the build); ``kernel_threads``: the numba threads of the steps until the next build."""
        self._kernel_threads = kernel_threads
        if self.law != "nufeb":
            return
        n = state.count
        if self.candidate_starts.shape[0] < n + 1:
            self.candidate_starts = np.zeros(state.capacity + 1, dtype=np.int64)
            self._candidate_counts = np.zeros(state.capacity, dtype=np.int64)

        def reserve(rows):
            if self.candidate_points.shape[0] < rows:
                self.candidate_points = np.zeros((rows, 4))

        def fill(capacity, fills):
            lattice_candidates(
                reference, state.species, state.radius, state.outer_radius, n, self.lattice, self.lattice_columns,
                self.lattice_slab, self.box, self.periodic, 0.5 * self.spheres.particle_diameter_m,
                self.spheres.particle_spacing_m, self.adhesion_cutoff, self.mechanics.verlet_skin_m,
                self._candidate_counts, self.candidate_points, capacity, fills,
            )

        capacity, fills = fill_in_blocks(fill, reserve, kernel_threads, self._points_per_particle * n)
        total = close_block_gaps(self.candidate_points.reshape(-1), capacity, fills, 4)
        self.candidate_starts[0] = 0
        np.cumsum(self._candidate_counts[:n], out=self.candidate_starts[1:n + 1])
        self._points_per_particle = total / max(n, 1)
        self.reference = reference

    def __call__(self, state: ParticleState, binding: np.ndarray) -> None:
        """Add the scaffold's force on every live particle to ``state.forces``; ``binding``
        (>= count,) kg: each particle's adhesion EPS mass."""
        if self.signed_distance.shape[0] < state.capacity:
            self.signed_distance = np.zeros(state.capacity)
        m = self.mechanics
        spheres = self.spheres
        if self.law == "wall":
            scaffold_forces(
                state.positions, state.velocities, state.radius, state.mass, state.count, self.code,
                self.params, self.grid, self.origin, self.spacing, m.wall_stiffness_n_m, m.wall_damping_per_s,
                state.forces, self.signed_distance,
            )
        elif self.law == "nufeb-layers":
            rigid_particle_scaffold_forces(
                state.positions, state.species, state.radius, state.outer_radius, binding, state.count, self.code, self.params,
                self.grid, self.origin, self.spacing, 0.5 * spheres.particle_diameter_m,
                spheres.particle_spacing_m, self.layer_depth_m, spheres.particle_mass_kg, m.contact_stiffness_n_m,
                m.adhesion_stiffness_per_s2, self.adhesion_cutoff, state.forces, self.signed_distance,
            )
        else:
            kernel_for(listed_lattice_scaffold_forces, self._kernel_threads)(
                state.positions, state.radius, state.outer_radius, binding, state.count,
                self.candidate_starts, self.candidate_points, self.reference, self.box,
                0.5 * spheres.particle_diameter_m, spheres.particle_mass_kg,
                m.contact_stiffness_n_m, m.adhesion_stiffness_per_s2, state.forces,
            )

    def project_out(self, state: ParticleState, box: np.ndarray) -> int:
        """Put particles placed where the contact law cannot free them back on the solid's
        surface; returns how many moved.

        Under the wall law, centres deeper than 0.9 r go to s = r. Under the rigid-particle laws
        a cell whose centre lies past the outermost plane of spheres (taken h / 2 deep for the
        sphere-by-sphere law) is held about as much inward as outward, so centres deeper than
        that plane go to the surface (s = 0), from where the law pushes them out as NUFEB's
        spheres would.
        """
        if self.law == "wall":
            depth_fraction, depth_offset, target_fraction = 0.9, 0.0, 1.0
        else:
            depth_fraction, depth_offset, target_fraction = 0.0, self.layer_depth_m, 0.0
        return int(project_out_of_solid(
            state.positions, state.radius, state.count, self.code, self.params, self.grid, self.origin,
            self.spacing, box, depth_fraction, depth_offset, target_fraction,
        ))


def adhesion_cutoffs(het_radius, eps_radius, sphere_radius, skin):
    """NUFEB's cell-sphere adhesion range per species (HET, EPS), m.

    fix epsadh takes its pairs from a half neighbour list whose cutoff is per type pair,
    maxrad_i + maxrad_j + skin, with maxrad a type's largest radius when the run starts (0 for a
    type with no particle then, as EPS in an inoculum of cells) and fixed for the run. So a HET
    adheres to a sphere within ``het_radius`` + r_s + skin, an EPS particle within
    ``eps_radius`` + r_s + skin, whatever their radii grow to.
    """
    return np.array([het_radius + sphere_radius + skin, eps_radius + sphere_radius + skin])


def scaffold_sphere_lattice(scaffold, scenario: Scenario) -> np.ndarray:
    """Which points of the rigid spheres' lattice lie inside the solid: bool (n_x, n_y, n_z).

    Point (i, j, k) is ((i + 1/2) h, (j + 1/2) h, (k + 1/2) h), h the scenario's
    ``scaffold.particle_spacing_m``, n = floor(L / h) per axis (the seed study's construction);
    evaluated one z plane at a time.
    """
    h = scenario.scaffold.particle_spacing_m
    axes = [(np.arange(int(np.floor(length / h + 1e-9))) + 0.5) * h for length in scenario.box.lengths]
    gx, gy = np.meshgrid(axes[0], axes[1], indexing="ij")
    occupied = np.zeros((axes[0].size, axes[1].size, axes[2].size), dtype=bool)
    for k, z in enumerate(axes[2]):
        points = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
        occupied[:, :, k] = (scaffold.sdf(points) < 0.0).reshape(gx.shape)
    return occupied


def scaffold_sphere_cells(lattice: np.ndarray, scenario: Scenario) -> np.ndarray:
    """Nutrient grid cells holding at least one sphere centre of ``lattice`` (from
    :func:`scaffold_sphere_lattice`): bool, the grid's shape."""
    h = scenario.scaffold.particle_spacing_m
    shape = tuple(scenario.grid.shape)
    cell = scenario.grid_spacing_m
    occupied = np.zeros(shape, dtype=bool)
    i, j, k = np.nonzero(lattice)
    index = [np.minimum(((n + 0.5) * h / cell).astype(np.int64), size - 1) for n, size in zip((i, j, k), shape)]
    occupied[index[0], index[1], index[2]] = True
    return occupied
