"""Structure-of-arrays particle state with a capacity that grows in place.

Particles are HET cells (species 0) and EPS particles (species 1). Arrays hold ``capacity``
rows; the first ``count`` are live. Shapes: positions, velocities, forces (capacity, 3) in m,
m/s, N; wall_shear (capacity, 2, 3) m (tangential history spring of the z-low and z-high walls);
species (capacity,) int8; radius, outer_radius (capacity,) m; mass, eps_mass (capacity,) kg;
ident (capacity,) int64 stable ids.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from porofilm.sim.kernels.permute import permute_rows

HET = 0
EPS = 1

_ARRAY_FIELDS = (
    "positions",
    "velocities",
    "forces",
    "wall_shear",
    "species",
    "radius",
    "outer_radius",
    "mass",
    "eps_mass",
    "ident",
)


@dataclass
class ParticleState:
    """All particle arrays plus the live count and the next free id."""

    positions: np.ndarray
    velocities: np.ndarray
    forces: np.ndarray
    wall_shear: np.ndarray
    species: np.ndarray
    radius: np.ndarray
    outer_radius: np.ndarray
    mass: np.ndarray
    eps_mass: np.ndarray
    ident: np.ndarray
    count: int = 0
    next_ident: int = 0
    grown_times: int = field(default=0, repr=False)
    _permute_scratch: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def empty(cls, capacity: int) -> ParticleState:
        """A state with room for ``capacity`` particles and none live."""
        capacity = max(int(capacity), 16)
        return cls(
            positions=np.zeros((capacity, 3)),
            velocities=np.zeros((capacity, 3)),
            forces=np.zeros((capacity, 3)),
            wall_shear=np.zeros((capacity, 2, 3)),
            species=np.zeros(capacity, dtype=np.int8),
            radius=np.zeros(capacity),
            outer_radius=np.zeros(capacity),
            mass=np.zeros(capacity),
            eps_mass=np.zeros(capacity),
            ident=np.zeros(capacity, dtype=np.int64),
        )

    @property
    def capacity(self) -> int:
        return self.positions.shape[0]

    def ensure_capacity(self, needed: int) -> None:
        """Grow every array (doubling) so that at least ``needed`` rows exist."""
        if needed <= self.capacity:
            return
        new_capacity = max(needed, 2 * self.capacity)
        for name in _ARRAY_FIELDS:
            old = getattr(self, name)
            grown = np.zeros((new_capacity,) + old.shape[1:], dtype=old.dtype)
            grown[: self.count] = old[: self.count]
            setattr(self, name, grown)
        self.grown_times += 1

    def add(
        self,
        positions: np.ndarray,
        radius: np.ndarray,
        mass: np.ndarray,
        species: np.ndarray | int = HET,
        eps_mass: np.ndarray | float = 0.0,
    ) -> None:
        """Append particles; the outer radius starts equal to the inner one (NUFEB's start)."""
        positions = np.atleast_2d(np.asarray(positions, dtype=float))
        n = positions.shape[0]
        start = self.count
        self.ensure_capacity(start + n)
        sl = slice(start, start + n)
        self.positions[sl] = positions
        self.velocities[sl] = 0.0
        self.forces[sl] = 0.0
        self.wall_shear[sl] = 0.0
        self.species[sl] = species
        self.radius[sl] = radius
        self.outer_radius[sl] = radius
        self.mass[sl] = mass
        self.eps_mass[sl] = eps_mass
        self.ident[sl] = np.arange(self.next_ident, self.next_ident + n)
        self.count = start + n
        self.next_ident += n

    def live(self, name: str) -> np.ndarray:
        """View of the live rows of one array."""
        return getattr(self, name)[: self.count]

    def reorder(self, order: np.ndarray) -> None:
        """Permute the live rows by ``order`` (shape (count,)), e.g. to sort by cell."""
        order = np.ascontiguousarray(order, dtype=np.int64)
        for name in _ARRAY_FIELDS:
            rows = getattr(self, name)[: self.count].reshape(self.count, -1)
            permute_rows(rows, order, self._scratch_for(rows))

    def _scratch_for(self, rows: np.ndarray) -> np.ndarray:
        """A kept 1-D buffer of ``rows``' dtype with room for all of it (grows by doubling)."""
        scratch = self._permute_scratch.get(rows.dtype)
        if scratch is None or scratch.shape[0] < rows.size:
            scratch = np.empty(max(rows.size, 2 * (0 if scratch is None else scratch.shape[0])), dtype=rows.dtype)
            self._permute_scratch[rows.dtype] = scratch
        return scratch

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Copies of the live rows, keyed by field name (for checkpoints and snapshots)."""
        return {name: self.live(name).copy() for name in _ARRAY_FIELDS}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], next_ident: int) -> ParticleState:
        """Rebuild a state from :meth:`to_arrays` output."""
        count = arrays["positions"].shape[0]
        state = cls.empty(max(2 * count, 1024))
        for name in _ARRAY_FIELDS:
            getattr(state, name)[:count] = arrays[name]
        state.count = count
        state.next_ident = int(next_ident)
        return state

    def counts(self) -> tuple[int, int]:
        """(number of HET, number of EPS) among live particles."""
        species = self.live("species")
        n_eps = int(np.count_nonzero(species == EPS))
        return self.count - n_eps, n_eps
