"""Numba kernels of the structured-grid operator and its geometric multigrid.

An operator on an (nx, ny, nz) grid is given by four float64 arrays of that shape (1/m^2):

  wx[i, j, k]  weight of the face between (i, j, k) and (i+1 mod nx, j, k)   (periodic x)
  wy[i, j, k]  weight of the face between (i, j, k) and (i, j+1 mod ny, k)   (periodic y)
  wz[i, j, k]  weight of the face between (i, j, k) and (i, j, k+1) for k < nz-1; at
               k = nz-1 the weight of the top face to the Dirichlet ghost (held at 0 in a
               correction, so it only enters the diagonal)
  diag         the diagonal: ``absorb`` + the sum of the cell's face weights, 0 for cells
               that take no part (solid), which are then held at 0

  (A x)_c = diag_c x_c - sum over faces f of c: w_f x_(neighbour across f).

An axis of length 1 has no faces (its weights are 0); an axis of length 2 has two distinct
faces between its cells (the inner one and the periodic one). Red-black Gauss-Seidel needs a
third colour on a periodic axis of odd length > 1, whose last layer neighbours its first:
colour 2 is the last x layer (odd nx) and the last y layer (odd ny), swept in lexicographic
order, serially; colours 0 and 1 are (i + j + k) mod 2 on the other cells, each an
independent set updated in parallel over x layers.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _neighbour_sum(wx, wy, wz, x, i, j, k, im, ip, jm, jp, nz):
    """Sum of w x over the face neighbours of one cell (scalar form, for the Newton kernels)."""
    s = wx[im, j, k] * x[im, j, k] + wx[i, j, k] * x[ip, j, k]
    s += wy[i, jm, k] * x[i, jm, k] + wy[i, j, k] * x[i, jp, k]
    if k > 0:
        s += wz[i, j, k - 1] * x[i, j, k - 1]
    if k < nz - 1:
        s += wz[i, j, k] * x[i, j, k + 1]
    return s


@njit(cache=True, inline="always")
def _wrap(i, n):
    im = i - 1 if i > 0 else n - 1
    ip = i + 1 if i < n - 1 else 0
    return im, ip


@njit(cache=True, inline="always")
def _column(wx, wy, wz, diag, x, b, i, j, im, ip, jm, jp):
    """The z columns (nz,) around cell column (i, j): x at it and its four face neighbours
    (west, east, south, north), the weights of its west, own x, south and own y faces, its
    z weights, diagonal and right-hand side."""
    return (x[i, j], x[im, j], x[ip, j], x[i, jm], x[i, jp], wx[im, j], wx[i, j], wy[i, jm], wy[i, j],
            wz[i, j], diag[i, j], b[i, j])


@njit(cache=True)
def _operator_row(wx, wy, wz, diag, x, b, out, i, j, im, ip, jm, jp, residual):
    """out[i, j, :] = (A x)[i, j, :], or (b - A x)[i, j, :] when ``residual``, for one z
    column (1-D loops)."""
    nz = x.shape[2]
    xc, xw, xe, xs, xn, wxw, wxc, wys, wyc, wzc, dc, bc = _column(wx, wy, wz, diag, x, b, i, j, im, ip, jm, jp)
    oc = out[i, j]
    for k in range(nz):
        s = wxw[k] * xw[k] + wxc[k] * xe[k] + wys[k] * xs[k] + wyc[k] * xn[k]
        oc[k] = dc[k] * xc[k] - s
    for k in range(nz - 1):
        oc[k] -= wzc[k] * xc[k + 1]
    for k in range(1, nz):
        oc[k] -= wzc[k - 1] * xc[k - 1]
    if residual:
        for k in range(nz):
            oc[k] = bc[k] - oc[k]


@njit(cache=True)
def _operator_layer(wx, wy, wz, diag, x, b, out, i, residual):
    """:func:`_operator_row` over the x layer i."""
    nx, ny = x.shape[0], x.shape[1]
    im, ip = _wrap(i, nx)
    for j in range(ny):
        jm, jp = _wrap(j, ny)
        _operator_row(wx, wy, wz, diag, x, b, out, i, j, im, ip, jm, jp, residual)


@njit(cache=True, parallel=True)
def residual_parallel(wx, wy, wz, diag, x, b, r):
    """r = b - A x (all arrays (nx, ny, nz)); parallel over x layers."""
    for i in prange(x.shape[0]):
        _operator_layer(wx, wy, wz, diag, x, b, r, i, True)


@njit(cache=True)
def residual_serial(wx, wy, wz, diag, x, b, r):
    """r = b - A x, one thread (coarse levels)."""
    for i in range(x.shape[0]):
        _operator_layer(wx, wy, wz, diag, x, b, r, i, True)


@njit(cache=True, parallel=True)
def apply_parallel(wx, wy, wz, diag, x, out):
    """out = A x; parallel over x layers."""
    for i in prange(x.shape[0]):
        _operator_layer(wx, wy, wz, diag, x, x, out, i, False)


@njit(cache=True)
def apply_serial(wx, wy, wz, diag, x, out):
    """out = A x, one thread."""
    for i in range(x.shape[0]):
        _operator_layer(wx, wy, wz, diag, x, x, out, i, False)


@njit(cache=True, inline="always")
def _relax_cell(wx, wy, wz, diag, x, b, i, j, k, im, ip, jm, jp, nz):
    d = diag[i, j, k]
    if d == 0.0:
        x[i, j, k] = 0.0
    else:
        x[i, j, k] = (b[i, j, k] + _neighbour_sum(wx, wy, wz, x, i, j, k, im, ip, jm, jp, nz)) / d


@njit(cache=True)
def _relax_row(wx, wy, wz, diag, x, b, i, j, im, ip, jm, jp, k0):
    """Gauss-Seidel on cells k0, k0 + 2, ... of one z column (neighbours of another colour)."""
    nz = x.shape[2]
    xc, xw, xe, xs, xn, wxw, wxc, wys, wyc, wzc, dc, bc = _column(wx, wy, wz, diag, x, b, i, j, im, ip, jm, jp)
    for k in range(k0, nz, 2):
        d = dc[k]
        if d == 0.0:
            xc[k] = 0.0
            continue
        s = bc[k] + wxw[k] * xw[k] + wxc[k] * xe[k] + wys[k] * xs[k] + wyc[k] * xn[k]
        if k > 0:
            s += wzc[k - 1] * xc[k - 1]
        if k < nz - 1:
            s += wzc[k] * xc[k + 1]
        xc[k] = s / d


@njit(cache=True)
def _relax_layer(wx, wy, wz, diag, x, b, colour, i, wrap_y):
    nx, ny = x.shape[0], x.shape[1]
    im, ip = _wrap(i, nx)
    j_end = ny - 1 if wrap_y else ny
    for j in range(j_end):
        jm, jp = _wrap(j, ny)
        _relax_row(wx, wy, wz, diag, x, b, i, j, im, ip, jm, jp, (i + j + colour) % 2)


def _wraps(shape):
    nx, ny = shape[0], shape[1]
    return nx % 2 == 1 and nx > 1, ny % 2 == 1 and ny > 1


@njit(cache=True, parallel=True)
def relax_colour_parallel(wx, wy, wz, diag, x, b, colour, wrap_x, wrap_y):
    """Gauss-Seidel update of colour 0 or 1 in place on x; parallel over x layers."""
    i_end = x.shape[0] - 1 if wrap_x else x.shape[0]
    for i in prange(i_end):
        _relax_layer(wx, wy, wz, diag, x, b, colour, i, wrap_y)


@njit(cache=True)
def relax_colour_serial(wx, wy, wz, diag, x, b, colour, wrap_x, wrap_y):
    """Gauss-Seidel update of colour 0 or 1 in place on x, one thread."""
    i_end = x.shape[0] - 1 if wrap_x else x.shape[0]
    for i in range(i_end):
        _relax_layer(wx, wy, wz, diag, x, b, colour, i, wrap_y)


@njit(cache=True)
def relax_wrap_layers(wx, wy, wz, diag, x, b, wrap_x, wrap_y, forward):
    """Gauss-Seidel on colour 2 (last x layer if wrap_x, last y layer if wrap_y) in
    lexicographic order, reversed when ``forward`` is False."""
    nx, ny, nz = x.shape
    for a in range(nx):
        i = a if forward else nx - 1 - a
        im, ip = _wrap(i, nx)
        whole_layer = wrap_x and i == nx - 1
        if not whole_layer and not wrap_y:
            continue
        for bj in range(ny):
            j = bj if forward else ny - 1 - bj
            if not whole_layer and j != ny - 1:
                continue
            jm, jp = _wrap(j, ny)
            for c in range(nz):
                k = c if forward else nz - 1 - c
                _relax_cell(wx, wy, wz, diag, x, b, i, j, k, im, ip, jm, jp, nz)


@njit(cache=True)
def _restrict_layer(fine, coarse, ci):
    nx, ny, nz = fine.shape
    cy, cz = coarse.shape[1], coarse.shape[2]
    for cj in range(cy):
        for ck in range(cz):
            s = 0.0
            for i in range(2 * ci, min(2 * ci + 2, nx)):
                for j in range(2 * cj, min(2 * cj + 2, ny)):
                    for k in range(2 * ck, min(2 * ck + 2, nz)):
                        s += fine[i, j, k]
            coarse[ci, cj, ck] = s


@njit(cache=True, parallel=True)
def restrict_parallel(fine, coarse):
    """coarse[I, J, K] = sum of fine over its 2x2x2 block (P^T, piecewise constant P)."""
    for ci in prange(coarse.shape[0]):
        _restrict_layer(fine, coarse, ci)


@njit(cache=True)
def restrict_serial(fine, coarse):
    """:func:`restrict_parallel` on one thread."""
    for ci in range(coarse.shape[0]):
        _restrict_layer(fine, coarse, ci)


@njit(cache=True)
def _prolong_layer(coarse, diag, fine, i):
    ny, nz = fine.shape[1], fine.shape[2]
    for j in range(ny):
        for k in range(nz):
            if diag[i, j, k] != 0.0:
                fine[i, j, k] += coarse[i // 2, j // 2, k // 2]


@njit(cache=True, parallel=True)
def prolong_add_parallel(coarse, diag, fine):
    """fine += P coarse on the cells that take part (diag != 0)."""
    for i in prange(fine.shape[0]):
        _prolong_layer(coarse, diag, fine, i)


@njit(cache=True)
def prolong_add_serial(coarse, diag, fine):
    """:func:`prolong_add_parallel` on one thread."""
    for i in range(fine.shape[0]):
        _prolong_layer(coarse, diag, fine, i)


@njit(cache=True)
def coarsen(wx, wy, wz, absorb, diag, face_factor, cwx, cwy, cwz, cabsorb, cdiag):
    """Aggregate 2x2x2 blocks: the coarse arrays (shape ceil(n/2) per axis, zeroed by the
    caller) from the fine ones. Coarse face weight = face_factor x sum of the fine faces
    that cross it (face_factor = 1 is the Galerkin product P^T A P of piecewise-constant
    P); coarse absorb = sum of the fine absorbs; a coarse cell takes part if any fine one
    does, and its diagonal is its absorb plus its face weights."""
    nx, ny, nz = diag.shape
    cx, cy, cz = cdiag.shape
    active = np.zeros((cx, cy, cz), dtype=np.bool_)
    for i in range(nx):
        ci = i // 2
        cross_x = nx > 1 and ci != ((i + 1) % nx) // 2
        for j in range(ny):
            cj = j // 2
            cross_y = ny > 1 and cj != ((j + 1) % ny) // 2
            for k in range(nz):
                if diag[i, j, k] == 0.0:
                    continue
                ck = k // 2
                active[ci, cj, ck] = True
                cabsorb[ci, cj, ck] += absorb[i, j, k]
                if cross_x:
                    cwx[ci, cj, ck] += face_factor * wx[i, j, k]
                if cross_y:
                    cwy[ci, cj, ck] += face_factor * wy[i, j, k]
                if k == nz - 1 or k % 2 == 1:
                    cwz[ci, cj, ck] += face_factor * wz[i, j, k]
    for ci in range(cx):
        cim = ci - 1 if ci > 0 else cx - 1
        for cj in range(cy):
            cjm = cj - 1 if cj > 0 else cy - 1
            for ck in range(cz):
                if not active[ci, cj, ck]:
                    continue
                d = cabsorb[ci, cj, ck] + cwx[ci, cj, ck] + cwy[ci, cj, ck] + cwz[ci, cj, ck]
                d += cwx[cim, cj, ck] + cwy[ci, cjm, ck]
                if ck > 0:
                    d += cwz[ci, cj, ck - 1]
                cdiag[ci, cj, ck] = d


@njit(cache=True)
def dense_matrix(wx, wy, wz, diag, index):
    """The operator as a dense (m, m) matrix over the cells with index >= 0 (m of them)."""
    nx, ny, nz = diag.shape
    m = 0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if index[i, j, k] >= 0:
                    m += 1
    a = np.zeros((m, m))
    for i in range(nx):
        im, ip = _wrap(i, nx)
        for j in range(ny):
            jm, jp = _wrap(j, ny)
            for k in range(nz):
                row = index[i, j, k]
                if row < 0:
                    continue
                a[row, row] += diag[i, j, k]
                _couple(a, row, index[ip, j, k], wx[i, j, k])
                _couple(a, row, index[im, j, k], wx[im, j, k])
                _couple(a, row, index[i, jp, k], wy[i, j, k])
                _couple(a, row, index[i, jm, k], wy[i, jm, k])
                if k < nz - 1:
                    _couple(a, row, index[i, j, k + 1], wz[i, j, k])
                if k > 0:
                    _couple(a, row, index[i, j, k - 1], wz[i, j, k - 1])
    return a


@njit(cache=True, inline="always")
def _couple(a, row, col, weight):
    if col >= 0 and weight != 0.0:
        a[row, col] -= weight


@njit(cache=True)
def gather(x, index, out):
    nx, ny, nz = x.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if index[i, j, k] >= 0:
                    out[index[i, j, k]] = x[i, j, k]


@njit(cache=True)
def scatter(values, index, x):
    nx, ny, nz = x.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                row = index[i, j, k]
                x[i, j, k] = values[row] if row >= 0 else 0.0


@njit(cache=True)
def masked_jacobian(lwx, lwy, lwz, ldiag, inactive, extra, wx, wy, wz, absorb, diag):
    """The Newton matrix P_I (L + diag(extra)) P_I + P_A diag(L) in structured form.

    L given by (lwx, lwy, lwz, ldiag); ``inactive`` bool (False on active and solid cells).
    Faces touching an active cell are dropped; an inactive cell keeps its full L diagonal
    (the dropped weight goes to its absorb) plus extra; an active cell keeps L's diagonal."""
    nx, ny, nz = ldiag.shape
    for i in range(nx):
        im, ip = _wrap(i, nx)
        for j in range(ny):
            jm, jp = _wrap(j, ny)
            for k in range(nz):
                here = inactive[i, j, k]
                wx[i, j, k] = lwx[i, j, k] if here and inactive[ip, j, k] else 0.0
                wy[i, j, k] = lwy[i, j, k] if here and inactive[i, jp, k] else 0.0
                if k < nz - 1:
                    wz[i, j, k] = lwz[i, j, k] if here and inactive[i, j, k + 1] else 0.0
                else:
                    wz[i, j, k] = lwz[i, j, k] if here else 0.0
    for i in range(nx):
        im, ip = _wrap(i, nx)
        for j in range(ny):
            jm, jp = _wrap(j, ny)
            for k in range(nz):
                if ldiag[i, j, k] == 0.0:
                    absorb[i, j, k] = 0.0
                    diag[i, j, k] = 0.0
                elif not inactive[i, j, k]:
                    absorb[i, j, k] = ldiag[i, j, k]
                    diag[i, j, k] = ldiag[i, j, k]
                else:
                    dropped = (lwx[i, j, k] - wx[i, j, k]) + (lwx[im, j, k] - wx[im, j, k])
                    dropped += (lwy[i, j, k] - wy[i, j, k]) + (lwy[i, jm, k] - wy[i, jm, k])
                    if k < nz - 1:
                        dropped += lwz[i, j, k] - wz[i, j, k]
                    if k > 0:
                        dropped += lwz[i, j, k - 1] - wz[i, j, k - 1]
                    absorb[i, j, k] = dropped + extra[i, j, k]
                    diag[i, j, k] = ldiag[i, j, k] + extra[i, j, k]


@njit(cache=True)
def dot(a, b):
    """sum a * b over all cells (one thread, fixed order: reproducible)."""
    fa = a.reshape(-1)
    fb = b.reshape(-1)
    s = 0.0
    for n in range(fa.size):
        s += fa[n] * fb[n]
    return s


@njit(cache=True)
def cg_step(alpha, p, q, x, r):
    """x += alpha p, r -= alpha q; returns ||r||^2."""
    fp = p.reshape(-1)
    fq = q.reshape(-1)
    fx = x.reshape(-1)
    fr = r.reshape(-1)
    s = 0.0
    for n in range(fx.size):
        fx[n] += alpha * fp[n]
        fr[n] -= alpha * fq[n]
        s += fr[n] * fr[n]
    return s


@njit(cache=True)
def cg_direction(beta, z, p):
    """p = z + beta p."""
    fz = z.reshape(-1)
    fp = p.reshape(-1)
    for n in range(fp.size):
        fp[n] = fz[n] + beta * fp[n]
