"""A scaffold family defined outside porofilm: one file, one registration.

A slab pierced by one square hole of side D a per unit cell (a = L_x / N_unit). Its signed
distance is sampled from voxels (kernel code CODE_GRID), so it needs no numba code of its own.
Importing this module registers it; pickling one of its scaffolds or its objective refers to
this module, so a worker process that unpickles them registers it too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from porofilm.families import CODE_GRID, ScaffoldFamily, register_family
from porofilm.geometry import Scaffold, ScaffoldKernelSpec, ScaffoldMetrics, VoxelScaffold

VOXEL_M = 0.5e-6
SCENARIO = Path(__file__).with_name("square_holes.toml")
"""A tiny box (10 um, 2x2x2 nutrient grid, uniform nutrients, 200 steps) for cheap runs."""


@dataclass(frozen=True)
class SquareHoles(Scaffold):
    """Solid slab z0 <= z <= z1 minus the square holes |u|, |v| < D a / 2 around the unit-cell
    centres, sampled at voxels of VOXEL_M (m)."""

    n_unit: int
    d_bar: float
    box_m: tuple[float, float, float] = (10e-6, 10e-6, 10e-6)
    material_z_m: tuple[float, float] = (2e-6, 6e-6)
    _voxels: VoxelScaffold = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        shape = tuple(int(round(length / VOXEL_M)) for length in self.box_m)
        x, y, z = ((np.arange(n) + 0.5) * VOXEL_M for n in shape)
        a = self.box_m[0] / self.n_unit
        u = np.abs(x - a * (np.floor(x / a) + 0.5))
        v = np.abs(y - a * (np.floor(y / a) + 0.5))
        half = 0.5 * self.d_bar * a
        hole = (u[:, None] < half) & (v[None, :] < half)
        slab = (z >= self.material_z_m[0]) & (z <= self.material_z_m[1])
        solid = ~hole[:, :, None] & slab[None, None, :]
        voxels = VoxelScaffold.from_array(solid, VOXEL_M, material_z_m=self.material_z_m)
        object.__setattr__(self, "_voxels", voxels)

    def kernel_spec(self) -> ScaffoldKernelSpec:
        return self._voxels.kernel_spec()

    def metrics(self) -> ScaffoldMetrics:
        return self._voxels.metrics()

    def describe(self) -> dict:
        return {"family": "square-holes", "n_unit": self.n_unit, "d_bar": self.d_bar,
                "box_m": self.box_m, "material_z_m": self.material_z_m}


FAMILY = register_family(ScaffoldFamily(
    name="square-holes", scaffold_class=SquareHoles, kernel_code=CODE_GRID, n_unit_range=(1, 4),
    d_bar_range=(0.2, 0.8), d_bar_meaning="hole side / unit cell", default_scenario=str(SCENARIO),
))
