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

from porofilm.sim.kernels.permute import gather_particles
from porofilm.sim.kernels.twin import for_kernel_threads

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
    _spare: dict = field(default_factory=dict, repr=False, compare=False)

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
        self._spare.clear()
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
        """Permute the live rows by ``order`` (shape (count,)), e.g. to sort by cell.

        All arrays are gathered in one pass into a spare set kept from call to call (so a large
        state pages in no fresh memory at each re-sort), then copied back: the arrays stay the
        same objects.
        """
        order = np.ascontiguousarray(order, dtype=np.int64)
        if order.shape != (self.count,):
            raise ValueError(f"order must have shape ({self.count},), got {order.shape}")
        current = [getattr(self, name) for name in _ARRAY_FIELDS]
        spare = [self._spare_like(name, array) for name, array in zip(_ARRAY_FIELDS, current)]
        for_kernel_threads(gather_particles)(order, *current, *spare)
        for array, gathered in zip(current, spare):
            array[: self.count] = gathered[: self.count]

    def _spare_like(self, name: str, array: np.ndarray) -> np.ndarray:
        """The kept spare array for field ``name``, of ``array``'s shape and dtype."""
        spare = self._spare.get(name)
        if spare is None or spare.shape != array.shape:
            spare = np.zeros_like(array)
            self._spare[name] = spare
        return spare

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
