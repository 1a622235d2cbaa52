"""The cubic nutrient grid laid over the simulation box."""

from __future__ import annotations

from dataclasses import dataclass

from porofilm.errors import InputError
from porofilm.validation import check_int_range, check_positive


@dataclass(frozen=True)
class NutrientGrid:
    """A regular grid of cubic cells of side ``spacing_m`` (m) over the box.

    Cell (i, j, k) spans [i h, (i+1) h] x [j h, (j+1) h] x [k h, (k+1) h]; its centre is at
    ((i + 1/2) h, (j + 1/2) h, (k + 1/2) h). Box lengths are ``shape * h``. Axis 0 is x,
    axis 1 is y (both periodic), axis 2 is z: z = 0 is the bottom wall (zero flux) and the top
    face z = Lz is held at the bulk concentration. A point x (m) lies in cell
    floor(x / h), clipped to [0, n - 1] on each axis.
    """

    shape: tuple[int, int, int]
    spacing_m: float

    def __post_init__(self) -> None:
        if not isinstance(self.shape, tuple) or len(self.shape) != 3:
            raise InputError("nutrients.grid.shape", self.shape, "must be a tuple of 3 integers")
        for axis, name in enumerate("xyz"):
            check_int_range(f"nutrients.grid.shape[{name}]", self.shape[axis], 1, 4096)
        object.__setattr__(self, "shape", tuple(int(n) for n in self.shape))
        check_positive("nutrients.grid.spacing_m", self.spacing_m, "m")

    @property
    def cell_volume_m3(self) -> float:
        """Volume of one grid cell, h^3 (m^3)."""
        return self.spacing_m**3

    @property
    def box_lengths_m(self) -> tuple[float, float, float]:
        """(Lx, Ly, Lz) = shape * h (m)."""
        return tuple(n * self.spacing_m for n in self.shape)

    @property
    def n_cells(self) -> int:
        nx, ny, nz = self.shape
        return nx * ny * nz
