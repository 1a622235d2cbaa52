"""Row permutation of particle arrays (the re-sort by cell before each neighbour-list build)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def permute_rows(values, order):
    """values[i] = values[order[i]] for the rows of ``values`` (n, k), n = len(order), in place.

    ``order`` (n,) int64 is a permutation of 0..n-1. Rows are gathered into a scratch copy and
    written back, both passes threaded.
    """
    n = order.shape[0]
    k = values.shape[1]
    scratch = np.empty((n, k), dtype=values.dtype)
    for i in prange(n):
        source = order[i]
        for c in range(k):
            scratch[i, c] = values[source, c]
    for i in prange(n):
        for c in range(k):
            values[i, c] = scratch[i, c]
