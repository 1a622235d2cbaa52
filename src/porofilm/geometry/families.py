"""The three scaffold families of the design study, built from (N_unit, D); their ranges,
kernel codes and default scenarios are their entries in :mod:`porofilm.families`.

All three share the unit-cell side a = L_x / N_unit (cubic cells tiling x and y from 0),
the material region z0 <= z <= z1 and its mid-plane z_mid = (z0 + z1) / 2, where a layer of
unit-cell centres sits (the pattern repeats in z with period a and is clipped to the region).
The paper's rule X_vac + X_vol = a / 2 fixes the solid part once the void part is chosen
(Zhai & Yeo 2023, J Mech Behav Biomed Mater, section 2).

Signed distance convention (all families): s > 0 in the fluid, s < 0 in the solid,
|grad s| = 1, grad s points from solid into fluid; exact Euclidean distances including
edges, corners, overlaps and the flat clipping planes (see :mod:`porofilm.geometry.kernels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import integrate

from porofilm.errors import InputError
from porofilm.families import family
from porofilm.geometry.base import Scaffold, ScaffoldKernelSpec, ScaffoldMetrics, validate_box

DEFAULT_BOX_M = (50e-6, 50e-6, 50e-6)
DEFAULT_MATERIAL_Z_M = (12.5e-6, 37.5e-6)


@dataclass(frozen=True)
class _Family(Scaffold):
    n_unit: int
    d_bar: float
    box_m: tuple[float, float, float] = DEFAULT_BOX_M
    material_z_m: tuple[float, float] = DEFAULT_MATERIAL_Z_M
    _spec: ScaffoldKernelSpec = field(init=False, repr=False, compare=False)

    family = ""

    def __post_init__(self):
        entry = family(self.family)
        n_unit, d_bar = entry.check_design(self.n_unit, self.d_bar)
        box, material = validate_box(self.box_m, self.material_z_m)
        if not math.isclose(box[0], box[1], rel_tol=1e-12):
            raise InputError("box_m", self.box_m, "must be square in x and y (cubic unit cells)")
        object.__setattr__(self, "n_unit", n_unit)
        object.__setattr__(self, "d_bar", d_bar)
        object.__setattr__(self, "box_m", box)
        object.__setattr__(self, "material_z_m", material)
        object.__setattr__(self, "_spec", ScaffoldKernelSpec.analytic(entry.kernel_code, self._params()))

    # geometry shared by the families
    @property
    def a_m(self) -> float:
        """Unit-cell side a = L_x / N_unit (m)."""
        return self.box_m[0] / self.n_unit

    @property
    def z_mid_m(self) -> float:
        """Mid-plane of the material region, a plane of unit-cell centres (m)."""
        return 0.5 * (self.material_z_m[0] + self.material_z_m[1])

    @property
    def thickness_m(self) -> float:
        return self.material_z_m[1] - self.material_z_m[0]

    def kernel_spec(self) -> ScaffoldKernelSpec:
        return self._spec

    def describe(self) -> dict:
        return {
            "family": self.family,
            "n_unit": self.n_unit,
            "d_bar": self.d_bar,
            "a_m": self.a_m,
            **self._feature(),
            "box_m": self.box_m,
            "material_z_m": self.material_z_m,
        }

    def _metrics_from(self, solid_volume: float, area: float, throat: float, min_feature: float) -> ScaffoldMetrics:
        lx, ly, lz = self.box_m
        material = lx * ly * self.thickness_m
        return ScaffoldMetrics(
            solid_fraction_material=solid_volume / material,
            solid_fraction_box=solid_volume / (lx * ly * lz),
            porosity=1.0 - solid_volume / material,
            wetted_area_m2=area,
            throat_diameter_m=max(throat, 0.0),
            method="closed form",
            min_feature_m=min_feature,
        )

    def _clip_faces(self) -> tuple[bool, bool]:
        """Whether the bottom / top clipping face borders fluid (not the box wall)."""
        z0, z1 = self.material_z_m
        return z0 > 0.0, z1 < self.box_m[2]

    def _layer_offsets(self, z: np.ndarray) -> np.ndarray:
        """Offset w of heights z from the nearest layer of unit-cell centres."""
        a = self.a_m
        return z - self.z_mid_m - a * np.floor((z - self.z_mid_m) / a + 0.5)

    def _layer_breaks(self, offsets) -> list[float]:
        """Heights inside the material region where w(z) equals one of ``offsets``."""
        z0, z1 = self.material_z_m
        a = self.a_m
        k_lo = math.floor((z0 - self.z_mid_m) / a) - 1
        k_hi = math.ceil((z1 - self.z_mid_m) / a) + 1
        breaks = {z0, z1}
        for k in range(k_lo, k_hi + 1):
            for off in offsets:
                z = self.z_mid_m + k * a + off
                if z0 < z < z1:
                    breaks.add(z)
        return sorted(breaks)


@dataclass(frozen=True)
class Membrane(_Family):
    """Porous membrane: a solid slab with one cylindrical through-hole per unit cell.

    Solid = {z0 <= z <= z1} minus the cylinders (x - x_c)^2 + (y - y_c)^2 < R^2 with axes
    along z through the cell centres x_c = (i + 1/2) a, y_c = (j + 1/2) a, R = R_vac = D a / 2,
    D in the family's range (:mod:`porofilm.families`). With rho the distance to the own cell's axis:

    - solid: s = -min(rho - R, z - z0, z1 - z);
    - fluid: s = sqrt(max(R - rho, 0)^2 + dist(z, [z0, z1])^2).
    """

    family = "membrane"

    @property
    def hole_radius_m(self) -> float:
        return 0.5 * self.d_bar * self.a_m

    def _params(self):
        z0, z1 = self.material_z_m
        return [self.a_m, self.hole_radius_m, z0, z1]

    def _feature(self) -> dict:
        return {"hole_radius_m": self.hole_radius_m, "solid_width_m": 0.5 * self.a_m - self.hole_radius_m}

    def metrics(self) -> ScaffoldMetrics:
        """Closed forms: V = T (L_x L_y - N^2 pi R^2); area = N^2 2 pi R T + faces; throat D a;
        thinnest wall, between neighbouring holes, a (1 - D)."""
        lx, ly, _ = self.box_m
        r = self.hole_radius_m
        t = self.thickness_m
        face = lx * ly - self.n_unit**2 * math.pi * r * r
        area = self.n_unit**2 * 2.0 * math.pi * r * t + face * sum(self._clip_faces())
        return self._metrics_from(face * t, area, 2.0 * r, self.a_m - 2.0 * r)


@dataclass(frozen=True)
class Lattice(_Family):
    """Lattice metamaterial: each unit cell minus three orthogonal square channels.

    With offsets (u, v, w) of a point from its unit-cell centre (cells repeat in z with
    period a around z_mid), the channels are |v|, |w| < l (along x), |u|, |w| < l (along y)
    and |u|, |v| < l (along z), l = l_vac = D a / 2, D in the family's range below 1; struts of width
    2 (a/2 - l) remain along the cell edges. Solid = {at least two of |u|, |v|, |w| >= l}
    clipped to z0 <= z <= z1.

    - solid: s = -min(sqrt(e_(1)^2 + e_(2)^2), z - z0, z1 - z), e_i = max(|u_i| - l, 0)
      and e_(1), e_(2) the two smallest (the nearest channel);
    - fluid: s = min over the three strut families of the distance to a product set:
      vertical struts sqrt(d_u^2 + d_v^2 + dist(z, [z0, z1])^2), struts along y
      sqrt(d_u^2 + dist(z, Z)^2), along x sqrt(d_v^2 + dist(z, Z)^2), d_i = max(l - |u_i|, 0),
      Z = {z in [z0, z1] : |w| >= l} the heights of horizontal struts.
    """

    family = "lattice"

    @property
    def channel_half_width_m(self) -> float:
        return 0.5 * self.d_bar * self.a_m

    def _strut_heights(self) -> tuple[float, float, bool]:
        """Lowest and highest z of Z (zero-length pieces dropped), and whether Z is non-empty."""
        a = self.a_m
        hw = self.channel_half_width_m
        z0, z1 = self.material_z_m
        tol = 1e-9 * a
        lows, highs = [], []
        k_lo = math.floor((z0 - self.z_mid_m) / a) - 1
        k_hi = math.ceil((z1 - self.z_mid_m) / a) + 1
        for k in range(k_lo, k_hi + 1):
            c = self.z_mid_m + k * a
            lo = max(c + hw, z0)
            hi = min(c + a - hw, z1)
            if hi - lo > tol:
                lows.append(lo)
                highs.append(hi)
        if not lows:
            return 0.0, 0.0, False
        return min(lows), max(highs), True

    def _params(self):
        z0, z1 = self.material_z_m
        bottom, top, nonempty = self._strut_heights()
        return [self.a_m, self.channel_half_width_m, z0, z1, self.z_mid_m, bottom, top,
                1.0 if nonempty else 0.0]

    def _feature(self) -> dict:
        return {"channel_half_width_m": self.channel_half_width_m,
                "strut_width_m": self.a_m - 2.0 * self.channel_half_width_m}

    def metrics(self) -> ScaffoldMetrics:
        """Closed forms from the cross-section, piecewise constant in z.

        Per unit cell, at heights with |w| < l the solid cross-section is (a - 2l)^2 with
        perimeter 4 (a - 2l); at |w| >= l it is a^2 - 4 l^2 with perimeter 8 l. Volume and
        side walls integrate these over the material region; each change between them adds a
        horizontal face 4 l (a - 2 l); the clipping faces add their cross-sections.
        Throat: 2 l, the width of the vertical channels; 2 sqrt(2) l when the region lies
        entirely within |w| < l (no horizontal struts, cross-shaped pores). Thinnest part: a
        strut, a - 2 l wide.
        """
        a = self.a_m
        hw = self.channel_half_width_m
        cells = self.n_unit**2
        area_in, area_out = (a - 2 * hw) ** 2, a * a - 4 * hw * hw
        perim_in, perim_out = 4 * (a - 2 * hw), 8 * hw
        breaks = self._layer_breaks((-hw, hw))
        volume = 0.0
        area = 0.0
        length_out = 0.0
        for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
            inner = abs(self._layer_offsets(np.array([0.5 * (lo + hi)]))[0]) < hw
            volume += (area_in if inner else area_out) * (hi - lo)
            area += (perim_in if inner else perim_out) * (hi - lo)
            length_out += 0.0 if inner else hi - lo
        area += (len(breaks) - 2) * abs(area_out - area_in)
        z0, z1 = self.material_z_m
        eps = 1e-9 * a
        for has_face, z in zip(self._clip_faces(), (z0 + eps, z1 - eps), strict=True):
            if has_face:
                inner = abs(self._layer_offsets(np.array([z]))[0]) < hw
                area += area_in if inner else area_out
        throat = 2.0 * hw if length_out > eps else 2.0 * math.sqrt(2.0) * hw
        return self._metrics_from(cells * volume, cells * area, throat, a - 2.0 * hw)


@dataclass(frozen=True)
class Spherepacking(_Family):
    """Non-convex porous media: one solid ball per unit cell at its centre, clipped.

    Balls of radius R = R_vol = D a / 2, D below sqrt(2) (the family's range), centred at ((i+1/2) a, (j+1/2) a,
    z_mid + k a); for D > 1 face neighbours overlap (never three at once, since
    R < a / sqrt(2)). Solid = (union of balls) intersected with z0 <= z <= z1 (a ball cut by
    the region boundary is cut flat).

    - fluid: s = min over layers k of the distance to the own column's clipped ball
      (projection onto a ball, or onto one of its flat disks when that leaves the region);
    - solid: s = -min(distance to the outside of the union of balls, z - z0, z1 - z), the
      first taken exactly over the exposed sphere patches and the circles where two spheres
      meet.
    """

    family = "spheres"

    @property
    def sphere_radius_m(self) -> float:
        return 0.5 * self.d_bar * self.a_m

    def _layer_range(self) -> tuple[int, int]:
        a = self.a_m
        r = self.sphere_radius_m
        z0, z1 = self.material_z_m
        ks = []
        for k in range(math.floor((z0 - self.z_mid_m) / a) - 2, math.ceil((z1 - self.z_mid_m) / a) + 3):
            c = self.z_mid_m + k * a
            if abs(min(max(c, z0), z1) - c) < r * (1.0 - 1e-12):
                ks.append(k)
        return (min(ks), max(ks)) if ks else (0, -1)

    def _params(self):
        z0, z1 = self.material_z_m
        k_min, k_max = self._layer_range()
        return [self.a_m, self.sphere_radius_m, z0, z1, self.z_mid_m, float(k_min), float(k_max)]

    def _feature(self) -> dict:
        return {"sphere_radius_m": self.sphere_radius_m,
                "void_width_m": 0.5 * self.a_m - self.sphere_radius_m}

    def narrowest_throat_m(self) -> float:
        """a (sqrt(2) - D), 0 for D >= sqrt(2) (:meth:`metrics`), without the quadrature."""
        return max(self.a_m * (math.sqrt(2.0) - self.d_bar), 0.0)

    def metrics(self) -> ScaffoldMetrics:
        """Volume and area by integrating exact cross-sections over z (adaptive quadrature
        to ~1e-10 relative); throat in closed form.

        Inside a unit cell's cube the union of balls at offset w from the layer centre is
        the own disk of radius r = sqrt(R^2 - w^2) cut by the a x a square (neighbours'
        parts lie inside it). Its area is pi r^2 minus four circular segments when r > a/2;
        the exposed sphere area per unit height is R times the arc angle inside the square,
        2 pi - 8 acos(a / (2 r)). Throat: the widest path crosses each layer's mid-plane at
        the centre of a square of four balls, at a / sqrt(2) from their centres, so a sphere
        of diameter a (sqrt(2) - D) passes and no larger one does (0 for D >= sqrt(2)).
        Thinnest part: a ball, D a across, or for D > 1 the neck where two balls meet,
        a sqrt(D^2 - 1) across.
        """
        a = self.a_m
        r_ball = self.sphere_radius_m
        half = 0.5 * a

        def disk_radius(z):
            w = self._layer_offsets(np.array([z]))[0]
            return math.sqrt(max(r_ball * r_ball - w * w, 0.0))

        def section(z):
            r = disk_radius(z)
            if r <= half:
                return math.pi * r * r
            seg = r * r * math.acos(half / r) - half * math.sqrt(r * r - half * half)
            return math.pi * r * r - 4.0 * seg

        def exposed(z):
            r = disk_radius(z)
            if r <= 0.0:
                return 0.0
            if r <= half:
                return 2.0 * math.pi * r_ball
            return r_ball * (2.0 * math.pi - 8.0 * math.acos(half / r))

        offsets = [half, -half, r_ball, -r_ball]
        if r_ball > half:
            w_c = math.sqrt(r_ball * r_ball - half * half)
            offsets += [w_c, -w_c]
        breaks = self._layer_breaks(offsets)
        volume = 0.0
        area = 0.0
        for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
            volume += integrate.quad(section, lo, hi, epsabs=0.0, epsrel=1e-11)[0]
            area += integrate.quad(exposed, lo, hi, epsabs=0.0, epsrel=1e-11)[0]
        z0, z1 = self.material_z_m
        for has_face, z in zip(self._clip_faces(), (z0, z1), strict=True):
            if has_face:
                area += section(z)
        cells = self.n_unit**2
        throat = self.narrowest_throat_m()
        neck = a * math.sqrt(self.d_bar**2 - 1.0) if self.d_bar > 1.0 else math.inf
        return self._metrics_from(cells * volume, cells * area, throat, min(self.d_bar * a, neck))


def make_scaffold(
    name: str,
    n_unit: int,
    d_bar: float,
    *,
    box_m=DEFAULT_BOX_M,
    material_z_m=DEFAULT_MATERIAL_Z_M,
) -> Scaffold:
    """The scaffold of a registered family (:mod:`porofilm.families`: "membrane", "lattice",
    "spheres", ...) for the design (n_unit, d_bar).

    n_unit: unit cells per box side, an integer in the family's range; d_bar: the family's D;
    box_m: (L_x, L_y, L_z) in m, square in x, y; material_z_m: (z0, z1) in m.
    """
    return family(name).build(n_unit, d_bar, box_m=box_m, material_z_m=material_z_m)
