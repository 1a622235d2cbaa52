"""Row permutation of particle arrays (the re-sort by cell before each neighbour-list build)."""

from __future__ import annotations

from numba import njit, prange


@njit(cache=True, parallel=True)
def permute_rows(values, order, scratch):
    """values[i] = values[order[i]] for the rows of ``values`` (n, k), n = len(order), in place.

    ``order`` (n,) int64 is a permutation of 0..n-1. Rows are gathered into ``scratch`` (>= n k
    elements of the dtype of ``values``; a buffer kept between calls, so that large states do not
    page in fresh memory at every re-sort) and written back, both passes threaded.
    """
    n = order.shape[0]
    k = values.shape[1]
    scratch = scratch[: n * k].reshape((n, k))
    for i in prange(n):
        source = order[i]
        for c in range(k):
            scratch[i, c] = values[source, c]
    for i in prange(n):
        for c in range(k):
            values[i, c] = scratch[i, c]
