"""Numba kernels of the elementwise parts of the semi-smooth Newton solver (steady mode).

Arrays are on the full (nx, ny, nz) grid; L is the unit-D operator in the structured form
of :mod:`porofilm.nutrients.multigrid_kernels` (lwx, lwy, lwz, ldiag in 1/m^2, ldiag = 0 on
cells that carry no nutrient, lwz[:, :, -1] the top-face weight 2 f / h^2). For one
nutrient with D (m^2/s), bulk value (kg/m^3), uptake capacity k (kg/m^3/s) and Monod
constant K (kg/m^3):

  G(c) = D L c - D bulk lwz_top + k f_K(c),   f_K(c) = c / (K + c) (0 for c <= 0),
  f_K = 1 for every c when K = 0 (a dry cell still demands k),

and the Newton merit is ||min(D ldiag c, G(c))||_2 over the cells that carry nutrient.
The kernels run on one thread, so sums have a fixed order.
"""

from __future__ import annotations

from numba import njit

from porofilm.nutrients.multigrid_kernels import apply_serial


@njit(cache=True, inline="always")
def _uptake_factor(c, half_saturation):
    if half_saturation == 0.0:
        return 1.0
    if c > 0.0:
        return c / (half_saturation + c)
    return 0.0


@njit(cache=True, inline="always")
def _uptake_slope(c, half_saturation):
    if half_saturation == 0.0 or not c > 0.0:
        return 0.0
    return half_saturation / ((half_saturation + c) * (half_saturation + c))


@njit(cache=True)
def gap_and_merit(lwx, lwy, lwz, ldiag, c, diffusion, bulk, capacity, half_saturation, gap):
    """Write G(c) into ``gap`` (0 where ldiag = 0); return sum of min(D ldiag c, G)^2."""
    nx, ny, nz = c.shape
    apply_serial(lwx, lwy, lwz, ldiag, c, gap)
    total = 0.0
    for i in range(nx):
        for j in range(ny):
            cc = c[i, j]
            gc = gap[i, j]
            dc = ldiag[i, j]
            kc = capacity[i, j]
            gc[nz - 1] -= bulk * lwz[i, j, nz - 1]
            for k in range(nz):
                if dc[k] == 0.0:
                    gc[k] = 0.0
                    continue
                g = diffusion * gc[k] + kc[k] * _uptake_factor(cc[k], half_saturation)
                gc[k] = g
                r = min(diffusion * dc[k] * cc[k], g)
                total += r * r
    return total


@njit(cache=True)
def active_set(ldiag, c, gap, diffusion, capacity, half_saturation, inactive, step_active, extra):
    """Split the cells: active (dry) where D ldiag c <= G. Writes ``inactive`` (bool),
    ``step_active`` (-c on active cells, else 0) and ``extra`` = k f_K'(c) / D (1/m^2) on
    inactive cells."""
    nx, ny, nz = c.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                d = ldiag[i, j, k]
                dry = d != 0.0 and diffusion * d * c[i, j, k] <= gap[i, j, k]
                wet = d != 0.0 and not dry
                inactive[i, j, k] = wet
                step_active[i, j, k] = -c[i, j, k] if dry else 0.0
                extra[i, j, k] = (capacity[i, j, k] * _uptake_slope(c[i, j, k], half_saturation) / diffusion
                                  if wet else 0.0)


@njit(cache=True)
def newton_rhs(ldiag, inactive, gap, l_step_active, step_active, diffusion, rhs):
    """Right-hand side of the unit-D Newton system: -G/D - L s_A on inactive cells,
    ldiag s_A on active ones, 0 elsewhere (kg/m^5)."""
    nx, ny, nz = gap.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if inactive[i, j, k]:
                    rhs[i, j, k] = (-gap[i, j, k] - diffusion * l_step_active[i, j, k]) / diffusion
                elif ldiag[i, j, k] != 0.0:
                    rhs[i, j, k] = ldiag[i, j, k] * step_active[i, j, k]
                else:
                    rhs[i, j, k] = 0.0


@njit(cache=True)
def trial_point(ldiag, c, step, fraction, clip, trial):
    """trial = c + fraction step (clipped at 0 when ``clip``) where ldiag != 0, else 0."""
    nx, ny, nz = c.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if ldiag[i, j, k] == 0.0:
                    trial[i, j, k] = 0.0
                    continue
                v = c[i, j, k] + fraction * step[i, j, k]
                trial[i, j, k] = max(v, 0.0) if clip else v


@njit(cache=True)
def make_dry_exact(ldiag, c, gap, diffusion):
    """Cells of the final dry set (D ldiag c <= G) become exactly 0; then c = max(c, 0)."""
    nx, ny, nz = c.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if diffusion * ldiag[i, j, k] * c[i, j, k] <= gap[i, j, k] or not c[i, j, k] > 0.0:
                    c[i, j, k] = 0.0
