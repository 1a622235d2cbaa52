"""Binds a scaffold's kernel record to the scaffold contact kernel for the run loop."""

from __future__ import annotations

import numpy as np

from porofilm.sim.kernels.scaffold import project_out_of_solid, scaffold_forces
from porofilm.sim.state import ParticleState


class ScaffoldContact:
    """Adds scaffold contact forces; keeps the last signed distance of every particle (m)."""

    def __init__(self, scaffold, stiffness_n_m: float, damping_per_s: float):
        spec = scaffold.kernel_spec()
        self.code = int(spec.code)
        self.params = np.ascontiguousarray(spec.params, dtype=np.float64)
        self.grid = np.ascontiguousarray(spec.grid, dtype=np.float64)
        self.origin = np.ascontiguousarray(spec.grid_origin_m, dtype=np.float64)
        self.spacing = float(spec.grid_spacing_m)
        self.stiffness = stiffness_n_m
        self.damping = damping_per_s
        self.signed_distance = np.zeros(0)

    def __call__(self, state: ParticleState) -> None:
        if self.signed_distance.shape[0] < state.capacity:
            self.signed_distance = np.zeros(state.capacity)
        scaffold_forces(
            state.positions, state.velocities, state.radius, state.mass, state.count, self.code, self.params,
            self.grid, self.origin, self.spacing, self.stiffness, self.damping, state.forces,
            self.signed_distance,
        )

    def project_out(self, state: ParticleState, box: np.ndarray, depth_fraction: float = 0.9) -> int:
        """Put particles found deep inside solid back on its surface; returns how many moved."""
        return int(project_out_of_solid(
            state.positions, state.radius, state.count, self.code, self.params, self.grid, self.origin,
            self.spacing, box, depth_fraction,
        ))

    def deepest_penetration_m(self, state: ParticleState) -> float:
        """How far the deepest particle centre lies inside solid (m, >= 0)."""
        s = self.signed_distance[: state.count]
        return float(max(0.0, -s.min(initial=0.0)))
