"""Numba kernels: exact signed distance and gradient of the scaffold families.

Every kernel is a pure scalar function of one point (x, y, z) in metres and a flat
``params`` array; it returns ``(s, gx, gy, gz)``. Sign convention: ``s > 0`` in the fluid
(distance to the nearest solid point), ``s < 0`` inside the solid (minus the distance to
the nearest fluid point). The gradient is ``(p - q) / s`` where ``q`` is the nearest point
of the other phase, so it has unit length and points from solid into fluid. On a medial
set (a ridge where two nearest points tie) one of the one-sided gradients is returned.

Kernel codes (numbered in :mod:`porofilm.families`) and the layout of ``params`` (all
lengths in m); every analytic layout starts with the side ``a`` and the material slab
``[z0, z1]`` at ``params[2:4]``, which the scaffold contact kernels read as a bound on the
distance to the solid:

=====  ==========  =========================================================================
code   family      params
=====  ==========  =========================================================================
0      none        ignored (may be empty); s = FAR_FLUID_M, gradient 0
1      membrane    [a, R_vac, z0, z1]
2      lattice     [a, l_vac, z0, z1, z_mid, zs_bottom, zs_top, zs_nonempty]
3      spheres     [a, R_vol, z0, z1, z_mid, k_min, k_max]
4      grid        [periodic_x, periodic_y]  (1.0 or 0.0; ``grid`` holds the SDF samples)
=====  ==========  =========================================================================

``a`` is the unit-cell side (cells tile x and y from 0, cell (i, j) spans [i a, (i+1) a]),
``[z0, z1]`` the material region, ``z_mid`` the z of a unit-cell centre (the pattern repeats
in z with period a around it). ``zs_bottom``, ``zs_top`` are the lowest and highest z of the
set where horizontal lattice struts exist inside the material region (``zs_nonempty`` 0.0
when there is none). ``k_min``, ``k_max`` bound the layers of spheres (centres at
``z_mid + k a``) whose clipped ball is not empty. For code 4 the samples ``grid[i, j, k]``
sit at ``grid_origin + (i, j, k) * grid_spacing``; a periodic axis wraps node n-1 onto node 0
(the grid spans exactly one period); on a non-periodic axis the end values extend half a
spacing beyond the end nodes, and farther out the point is far fluid.

Every kernel is periodic in x and y with the period of its pattern (a divides the box).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from porofilm.families import CODE_GRID, CODE_LATTICE, CODE_MEMBRANE, CODE_NONE, CODE_SPHERES  # noqa: F401

FAR_FLUID_M = 1.0e30
"""Signed distance reported where there is no scaffold (code 0, or outside a grid)."""


@njit(cache=True, inline="always", error_model="numpy")
def _fold(x, a):
    """Offset of x from the nearest cell centre (centres at (i + 1/2) a): in [-a/2, a/2)."""
    return x - a * (math.floor(x / a) + 0.5)


@njit(cache=True, inline="always", error_model="numpy")
def _sign(x):
    return 1.0 if x >= 0.0 else -1.0


@njit(cache=True, inline="always", error_model="numpy")
def _finish(s, dx, dy, dz):
    """Gradient (p - q) / s from the displacement p - q to the nearest other-phase point."""
    if s != 0.0:
        inv = 1.0 / s
        return s, dx * inv, dy * inv, dz * inv
    return s, 0.0, 0.0, 0.0


# --------------------------------------------------------------------------- membrane


@njit(cache=True, inline="always", error_model="numpy")
def membrane_sdf(params, x, y, z):
    """Slab z0 <= z <= z1 minus one cylinder of radius R per cell, axis along z."""
    a = params[0]
    radius = params[1]
    z0 = params[2]
    z1 = params[3]
    u = _fold(x, a)
    v = _fold(y, a)
    rho = math.sqrt(u * u + v * v)
    if rho > 0.0:
        eu = u / rho
        ev = v / rho
    else:
        eu = 1.0
        ev = 0.0
    if rho >= radius and z0 <= z <= z1:
        # Solid: nearest fluid is the hole wall or one of the two faces.
        to_hole = rho - radius
        to_bottom = z - z0
        to_top = z1 - z
        if to_hole <= to_bottom and to_hole <= to_top:
            return _finish(-to_hole, to_hole * eu, to_hole * ev, 0.0)
        if to_bottom <= to_top:
            return _finish(-to_bottom, 0.0, 0.0, to_bottom)
        return _finish(-to_top, 0.0, 0.0, -to_top)
    # Fluid: nearest solid point has rho clamped up to R and z clamped into the slab.
    dr = rho - radius if rho < radius else 0.0
    if z < z0:
        dz = z - z0
    elif z > z1:
        dz = z - z1
    else:
        dz = 0.0
    s = math.sqrt(dr * dr + dz * dz)
    return _finish(s, dr * eu, dr * ev, dz)


# --------------------------------------------------------------------------- lattice


@njit(cache=True, inline="always", error_model="numpy")
def _strut_z_distance(z, a, half_width, z_mid, bottom, top, nonempty):
    """Distance and signed displacement z - q from z to the set of heights (inside the
    material region) where horizontal struts exist: |z - (z_mid + k a)| >= l."""
    if nonempty == 0.0:
        return FAR_FLUID_M, 0.0
    if z > top:
        return z - top, z - top
    if z < bottom:
        return bottom - z, z - bottom
    w = z - z_mid - a * math.floor((z - z_mid) / a + 0.5)
    if abs(w) >= half_width:
        return 0.0, 0.0
    centre = z - w
    best = FAR_FLUID_M
    disp = 0.0
    up = centre + half_width
    if up <= top:
        best = up - z
        disp = z - up
    down = centre - half_width
    if down >= bottom and z - down < best:
        best = z - down
        disp = z - down
    return best, disp


@njit(cache=True, inline="always", error_model="numpy")
def lattice_sdf(params, x, y, z):
    """Cells minus three orthogonal square channels of half-width l, clipped to the slab.

    Pattern solid: at least two of |u|, |v|, |w| >= l (offsets from the cell centre).
    """
    a = params[0]
    hw = params[1]
    z0 = params[2]
    z1 = params[3]
    z_mid = params[4]
    u = _fold(x, a)
    v = _fold(y, a)
    w = z - z_mid - a * math.floor((z - z_mid) / a + 0.5)
    pu = abs(u)
    pv = abs(v)
    pw = abs(w)
    su = _sign(u)
    sv = _sign(v)
    sw = _sign(w)
    n_wide = (pu >= hw) + (pv >= hw) + (pw >= hw)
    if n_wide >= 2 and z0 <= z <= z1:
        # Solid: nearest fluid is a channel (product of two open intervals) or a face.
        eu = pu - hw if pu > hw else 0.0
        ev = pv - hw if pv > hw else 0.0
        ew = pw - hw if pw > hw else 0.0
        # the channel is reached by moving along the two axes with the smallest excess
        if eu >= ev and eu >= ew:
            du, dv, dw = 0.0, ev * sv, ew * sw
            d = math.sqrt(ev * ev + ew * ew)
        elif ev >= ew:
            du, dv, dw = eu * su, 0.0, ew * sw
            d = math.sqrt(eu * eu + ew * ew)
        else:
            du, dv, dw = eu * su, ev * sv, 0.0
            d = math.sqrt(eu * eu + ev * ev)
        to_bottom = z - z0
        to_top = z1 - z
        if d <= to_bottom and d <= to_top:
            return _finish(-d, du, dv, dw)
        if to_bottom <= to_top:
            return _finish(-to_bottom, 0.0, 0.0, to_bottom)
        return _finish(-to_top, 0.0, 0.0, -to_top)
    # Fluid: nearest of the three clipped strut families.
    du = -su * (hw - pu) if pu < hw else 0.0
    dv = -sv * (hw - pv) if pv < hw else 0.0
    if z < z0:
        dz_slab = z - z0
    elif z > z1:
        dz_slab = z - z1
    else:
        dz_slab = 0.0
    dist_set, dz_set = _strut_z_distance(
        z, a, hw, z_mid, params[5], params[6], params[7]
    )
    # vertical struts (|u| >= l and |v| >= l) span the whole slab
    best = du * du + dv * dv + dz_slab * dz_slab
    bx, by, bz = du, dv, dz_slab
    if dist_set < FAR_FLUID_M:
        along_y = du * du + dz_set * dz_set  # struts along y: |u| >= l, |w| >= l
        if along_y < best:
            best = along_y
            bx, by, bz = du, 0.0, dz_set
        along_x = dv * dv + dz_set * dz_set  # struts along x: |v| >= l, |w| >= l
        if along_x < best:
            best = along_x
            bx, by, bz = 0.0, dv, dz_set
    return _finish(math.sqrt(best), bx, by, bz)


# --------------------------------------------------------------------------- spheres


@njit(cache=True, inline="always", error_model="numpy")
def _clipped_ball_distance(u, v, w, radius, disk_lo, disk_hi):
    """Nearest point of {|q| <= R} intersected with {disk_lo <= q_z <= disk_hi}
    (coordinates relative to the ball centre) from an outside point (u, v, w).

    Returns (distance squared, du, dv, dw) with d* = p - q.
    """
    r2 = u * u + v * v + w * w
    r = math.sqrt(r2)
    if r > radius:
        qz = w * (radius / r)
        if disk_lo <= qz <= disk_hi:
            f = 1.0 - radius / r
            return (r - radius) * (r - radius), u * f, v * f, w * f
    # The projection leaves the slab: the nearest point lies on one of the flat disks.
    rho = math.sqrt(u * u + v * v)
    best = FAR_FLUID_M
    bu = 0.0
    bv = 0.0
    bw = 0.0
    for plane in (disk_lo, disk_hi):
        if abs(plane) <= radius:
            disk_r = math.sqrt(radius * radius - plane * plane)
            if rho > disk_r:
                f = 1.0 - disk_r / rho
                du = u * f
                dv = v * f
            else:
                du = 0.0
                dv = 0.0
            dw = w - plane
            d2 = du * du + dv * dv + dw * dw
            if d2 < best:
                best = d2
                bu, bv, bw = du, dv, dw
    return best, bu, bv, bw


@njit(cache=True, inline="always", error_model="numpy")
def _inside(u, v, w, cu, cv, cw, r2):
    du = u - cu
    dv = v - cv
    dw = w - cw
    return du * du + dv * dv + dw * dw < r2


@njit(cache=True, inline="always", error_model="numpy")
def _union_interior_distance(u, v, w, a, radius):
    """Distance from a point inside the union of balls (simple cubic lattice, spacing a,
    R < a / sqrt(2)) to the nearest point outside the union.

    (u, v, w) >= 0 are offsets from the nearest centre, folded into the octant
    [0, a/2]^3. By the reflection symmetries the nearest outside point lies in the same
    octant, where only the own ball and its +x, +y, +z neighbours are present; no three
    of them meet, so the candidates are the radial projections onto the four spheres and
    the nearest points on the three circles where the own sphere meets a neighbour.
    Returns (distance, du, dv, dw) with d* = p - q.
    """
    r2 = radius * radius
    best = FAR_FLUID_M
    bu = 0.0
    bv = 0.0
    bw = 0.0
    # sphere candidates: centres (0,0,0), (a,0,0), (0,a,0), (0,0,a)
    for n in range(4):
        cu = a if n == 1 else 0.0
        cv = a if n == 2 else 0.0
        cw = a if n == 3 else 0.0
        du = u - cu
        dv = v - cv
        dw = w - cw
        r = math.sqrt(du * du + dv * dv + dw * dw)
        if r > 0.0:
            f = radius / r
            qu = cu + du * f
            qv = cv + dv * f
            qw = cw + dw * f
        else:
            qu = cu + radius
            qv = cv
            qw = cw
        ok = True
        for m in range(4):
            if m != n:
                mu = a if m == 1 else 0.0
                mv = a if m == 2 else 0.0
                mw = a if m == 3 else 0.0
                if _inside(qu, qv, qw, mu, mv, mw, r2):
                    ok = False
        if ok:
            d = abs(r - radius)
            if d < best:
                best = d
                bu, bv, bw = u - qu, v - qv, w - qw
    # circle candidates between the own ball and each neighbour (midplane at a/2)
    circle_r2 = r2 - 0.25 * a * a
    if circle_r2 > 0.0:
        circle_r = math.sqrt(circle_r2)
        for n in range(1, 4):
            # in-plane coordinates (p1, p2) and the coordinate normal to the midplane
            if n == 1:
                p1, p2 = v, w
            elif n == 2:
                p1, p2 = u, w
            else:
                p1, p2 = u, v
            rho = math.sqrt(p1 * p1 + p2 * p2)
            if rho > 0.0:
                q1 = p1 * circle_r / rho
                q2 = p2 * circle_r / rho
            else:
                q1 = circle_r
                q2 = 0.0
            if n == 1:
                qu, qv, qw = 0.5 * a, q1, q2
            elif n == 2:
                qu, qv, qw = q1, 0.5 * a, q2
            else:
                qu, qv, qw = q1, q2, 0.5 * a
            ok = True
            for m in range(1, 4):
                if m != n:
                    mu = a if m == 1 else 0.0
                    mv = a if m == 2 else 0.0
                    mw = a if m == 3 else 0.0
                    if _inside(qu, qv, qw, mu, mv, mw, r2):
                        ok = False
            if ok:
                du = u - qu
                dv = v - qv
                dw = w - qw
                d = math.sqrt(du * du + dv * dv + dw * dw)
                if d < best:
                    best = d
                    bu, bv, bw = du, dv, dw
    return best, bu, bv, bw


@njit(cache=True, inline="always", error_model="numpy")
def spheres_sdf(params, x, y, z):
    """Union of balls of radius R at the cell centres (layers z_mid + k a), clipped to the slab."""
    a = params[0]
    radius = params[1]
    z0 = params[2]
    z1 = params[3]
    z_mid = params[4]
    k_min = int(params[5])
    k_max = int(params[6])
    u = _fold(x, a)
    v = _fold(y, a)
    k_near = math.floor((z - z_mid) / a + 0.5)
    w = z - z_mid - a * k_near
    r2 = radius * radius
    if z0 <= z <= z1:
        pu = abs(u)
        pv = abs(v)
        pw = abs(w)
        inside = (
            _inside(pu, pv, pw, 0.0, 0.0, 0.0, r2)
            or _inside(pu, pv, pw, a, 0.0, 0.0, r2)
            or _inside(pu, pv, pw, 0.0, a, 0.0, r2)
            or _inside(pu, pv, pw, 0.0, 0.0, a, r2)
        )
        if inside:
            d, du, dv, dw = _union_interior_distance(pu, pv, pw, a, radius)
            to_bottom = z - z0
            to_top = z1 - z
            if d <= to_bottom and d <= to_top:
                return _finish(-d, du * _sign(u), dv * _sign(v), dw * _sign(w))
            if to_bottom <= to_top:
                return _finish(-to_bottom, 0.0, 0.0, to_bottom)
            return _finish(-to_top, 0.0, 0.0, -to_top)
    # Fluid: within a layer the own column's ball is the nearest (distance to a convex body
    # of revolution grows with the distance from its axis); search the layers outwards.
    if k_max < k_min:
        return FAR_FLUID_M, 0.0, 0.0, 0.0
    k_start = int(k_near)
    if k_start < k_min:
        k_start = k_min
    if k_start > k_max:
        k_start = k_max
    best = FAR_FLUID_M
    bu = 0.0
    bv = 0.0
    bw = 0.0
    for direction in (1, -1):  # upwards from k_start, then downwards from k_start - 1
        k = k_start if direction == 1 else k_start - 1
        while k_min <= k <= k_max:
            cz = z_mid + a * k
            gap = direction * (cz - z) - radius
            if gap > 0.0 and gap * gap >= best:
                break
            d2, du, dv, dw = _clipped_ball_distance(u, v, z - cz, radius, z0 - cz, z1 - cz)
            if d2 < best:
                best = d2
                bu, bv, bw = du, dv, dw
            k += direction
    return _finish(math.sqrt(best), bu, bv, bw)


# --------------------------------------------------------------------------- grid


@njit(cache=True, inline="always", error_model="numpy")
def _grid_axis(x, origin, spacing, n, periodic):
    """Lower node index, upper node index and fraction along one axis; i0 < 0 if outside."""
    t = (x - origin) / spacing
    if periodic:
        t = t - n * math.floor(t / n)
        i0 = int(math.floor(t))
        if i0 >= n:
            i0 = n - 1
        f = t - i0
        i1 = i0 + 1
        if i1 == n:
            i1 = 0
        return i0, i1, f
    # the grid covers half a cell beyond its end nodes (cell-centred samples)
    if t < -0.5 or t > n - 0.5:
        return -1, -1, 0.0
    if t < 0.0:
        t = 0.0
    elif t > n - 1:
        t = n - 1.0
    i0 = int(math.floor(t))
    if i0 >= n - 1:
        i0 = n - 2 if n > 1 else 0
    i1 = i0 + 1 if n > 1 else 0
    return i0, i1, t - i0


@njit(cache=True, inline="always", error_model="numpy")
def grid_sdf(params, grid, grid_origin, grid_spacing, x, y, z):
    """Trilinear interpolation of SDF samples and the exact gradient of the interpolant."""
    nx, ny, nz = grid.shape
    i0, i1, fx = _grid_axis(x, grid_origin[0], grid_spacing, nx, params[0] != 0.0)
    j0, j1, fy = _grid_axis(y, grid_origin[1], grid_spacing, ny, params[1] != 0.0)
    k0, k1, fz = _grid_axis(z, grid_origin[2], grid_spacing, nz, False)
    if i0 < 0 or j0 < 0 or k0 < 0:
        return FAR_FLUID_M, 0.0, 0.0, 0.0
    c000 = grid[i0, j0, k0]
    c100 = grid[i1, j0, k0]
    c010 = grid[i0, j1, k0]
    c110 = grid[i1, j1, k0]
    c001 = grid[i0, j0, k1]
    c101 = grid[i1, j0, k1]
    c011 = grid[i0, j1, k1]
    c111 = grid[i1, j1, k1]
    c00 = c000 + (c100 - c000) * fx
    c10 = c010 + (c110 - c010) * fx
    c01 = c001 + (c101 - c001) * fx
    c11 = c011 + (c111 - c011) * fx
    c0 = c00 + (c10 - c00) * fy
    c1 = c01 + (c11 - c01) * fy
    s = c0 + (c1 - c0) * fz
    inv_h = 1.0 / grid_spacing
    d00 = c100 - c000
    d10 = c110 - c010
    d01 = c101 - c001
    d11 = c111 - c011
    gx = ((d00 + (d10 - d00) * fy) * (1.0 - fz) + (d01 + (d11 - d01) * fy) * fz) * inv_h
    gy = ((c10 - c00) * (1.0 - fz) + (c11 - c01) * fz) * inv_h
    gz = (c1 - c0) * inv_h
    return s, gx, gy, gz


# --------------------------------------------------------------------------- dispatch


@njit(cache=True, inline="always", error_model="numpy")
def sdf_and_gradient(code, params, grid, grid_origin, grid_spacing, x, y, z):
    """Signed distance (m) and its gradient at one point (x, y, z) in m.

    ``code`` and ``params`` as in the module docstring; ``grid`` (float64, 3-D),
    ``grid_origin`` (float64, (3,)) and ``grid_spacing`` (m) are read by code 4 only.
    Returns ``(s, gx, gy, gz)``.
    """
    if code == CODE_GRID:
        return grid_sdf(params, grid, grid_origin, grid_spacing, x, y, z)
    return analytic_sdf_and_gradient(code, params, x, y, z)


@njit(cache=True, inline="always", error_model="numpy")
def analytic_sdf_and_gradient(code, params, x, y, z):
    """:func:`sdf_and_gradient` for the analytic codes 0 to 3 only (code 4 returns far fluid).

    It takes no grid arrays, which spares the reference counting numba does for array
    arguments of an inlined call: measured about 2x cheaper per point.
    """
    if code == CODE_MEMBRANE:
        return membrane_sdf(params, x, y, z)
    if code == CODE_LATTICE:
        return lattice_sdf(params, x, y, z)
    if code == CODE_SPHERES:
        return spheres_sdf(params, x, y, z)
    return FAR_FLUID_M, 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def analytic_sdf_and_gradient_serial(code, params, points):
    """Single-threaded :func:`analytic_sdf_and_gradient` over ``points`` (n, 3)."""
    n = points.shape[0]
    s = np.empty(n)
    grad = np.empty((n, 3))
    for i in range(n):
        si, gx, gy, gz = analytic_sdf_and_gradient(code, params, points[i, 0], points[i, 1], points[i, 2])
        s[i] = si
        grad[i, 0] = gx
        grad[i, 1] = gy
        grad[i, 2] = gz
    return s, grad


@njit(cache=True, parallel=True)
def sdf_and_gradient_many(code, params, grid, grid_origin, grid_spacing, points):
    """Vectorized :func:`sdf_and_gradient` over ``points`` (n, 3) -> (s (n,), grad (n, 3))."""
    n = points.shape[0]
    s = np.empty(n)
    grad = np.empty((n, 3))
    for i in prange(n):
        si, gx, gy, gz = sdf_and_gradient(
            code, params, grid, grid_origin, grid_spacing, points[i, 0], points[i, 1], points[i, 2]
        )
        s[i] = si
        grad[i, 0] = gx
        grad[i, 1] = gy
        grad[i, 2] = gz
    return s, grad
