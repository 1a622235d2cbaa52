"""Independent solid/fluid indicators written straight from the family definitions."""

from __future__ import annotations

import numpy as np


def _offsets(coord, a):
    return coord - a * (np.floor(coord / a) + 0.5)


def _in_slab(z, scaffold):
    z0, z1 = scaffold.material_z_m
    return (z >= z0) & (z <= z1)


def is_solid(scaffold, points: np.ndarray) -> np.ndarray:
    """True where ``points`` (n, 3) lie in the solid, by the set definitions only."""
    x, y, z = points.T
    a = scaffold.a_m
    family = scaffold.family
    if family == "membrane":
        u, v = _offsets(x, a), _offsets(y, a)
        return _in_slab(z, scaffold) & (u * u + v * v >= scaffold.hole_radius_m**2)
    zm = scaffold.z_mid_m
    if family == "lattice":
        hw = scaffold.channel_half_width_m
        w = z - zm - a * np.floor((z - zm) / a + 0.5)
        wide = (
            (np.abs(_offsets(x, a)) >= hw).astype(int)
            + (np.abs(_offsets(y, a)) >= hw)
            + (np.abs(w) >= hw)
        )
        return _in_slab(z, scaffold) & (wide >= 2)
    if family == "spheres":
        r = scaffold.sphere_radius_m
        inside = np.zeros(len(points), dtype=bool)
        i0 = np.floor(x / a)
        j0 = np.floor(y / a)
        k0 = np.round((z - zm) / a)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                for dk in (-1, 0, 1):
                    cx = (i0 + di + 0.5) * a
                    cy = (j0 + dj + 0.5) * a
                    cz = zm + (k0 + dk) * a
                    inside |= (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 < r * r
        return _in_slab(z, scaffold) & inside
    raise ValueError(family)
