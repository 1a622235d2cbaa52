"""Counter-based random numbers: a uniform draw is a pure function of (seed, step, id, k).

Every draw in the biology is keyed by the run seed, the time step, the particle's stable id and a
draw index, so a run is reproducible whatever the particle order or the number of threads, and a
resumed run draws exactly what the uninterrupted run drew. The mixer is SplitMix64
(Steele, Lea & Flood 2014, "Fast splittable pseudorandom number generators", OOPSLA).
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


@njit(cache=True, inline="always")
def _splitmix64(z):
    z = (z ^ (z >> uint64(30))) * _MIX1
    z = (z ^ (z >> uint64(27))) * _MIX2
    return z ^ (z >> uint64(31))


@njit(cache=True)
def uniform01(seed, step, ident, k):
    """Uniform double in [0, 1) keyed by four non-negative integers."""
    z = _splitmix64(uint64(seed) + _GOLDEN)
    z = _splitmix64(z ^ (uint64(step) * _GOLDEN))
    z = _splitmix64(z ^ (uint64(ident) + _MIX1))
    z = _splitmix64(z ^ (uint64(k) * _MIX2))
    return float(z >> uint64(11)) * (1.0 / 9007199254740992.0)
