"""Where the pair laws of the NUFEB v1 model act (SPEC section 5), and which pairs a
neighbour-list build keeps.

Shared by the list build (``neighbors``), which marks the adhesion pairs and keeps only the
pairs that may act before the next build, and the force pass (``forces``), which skips the
listed pairs that cannot act now.
"""

from __future__ import annotations

import numpy as np
from numba import njit

ADHERES = np.uint32(1 << 31)
"""Bit of a listed partner index: the pair was within its adhesion cutoff at the list build."""
PARTNER = np.uint32((1 << 31) - 1)
"""Mask of a listed partner index that leaves the particle row."""

SURELY = 1e-9
"""Relative margin on squared distances that no rounding of :func:`may_act`'s tests exceeds."""


@njit(cache=True, inline="always")
def adhesion_end(outer_sum):
    """Where EPS adhesion ends (m): NUFEB's fix epsadh binds a listed pair for
    R_i + R_j < d < 2 (R_i + R_j), ``outer_sum`` R_i + R_j (m; a cell and a scaffold sphere alike)."""
    return 2.0 * outer_sum


@njit(cache=True, inline="always")
def interaction_end(radius_sum, outer_sum):
    """The distance (m) beyond which a pair feels neither contact (d < r_i + r_j,
    ``radius_sum``) nor adhesion (:func:`adhesion_end` of ``outer_sum`` R_i + R_j)."""
    return max(radius_sum, adhesion_end(outer_sum))


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def may_act(dsq, radius_sum, outer_sum, adheres):
    """Whether a pair at squared distance ``dsq`` (m^2) may feel contact (d < r_i + r_j,
    ``radius_sum``) or, if it ``adheres``, adhesion (R_i + R_j < d < 2 (R_i + R_j), ``outer_sum``
    R_i + R_j): false only where ``forces._pair_force`` is surely 0 (outside both ranges by more
    than the relative margin :data:`SURELY` on d^2). A NaN distance may act, so that it reaches
    the forces. Evaluated without a branch.

    A pair it rejects would add exactly 0, so skipping it changes no bit."""
    shell = outer_sum * outer_sum
    touching = not (dsq > radius_sum * radius_sum * (1.0 + SURELY))
    in_band = not (dsq < shell * (1.0 - SURELY)) and not (dsq > 4.0 * shell * (1.0 + SURELY))
    return touching | (adheres & in_band)


@njit(cache=True, inline="always")
def stays_listed(dsq, radius_sum, outer_sum, adheres, travel):
    """Whether a pair at squared distance ``dsq`` (m^2) at the build may act before its distance
    has shrunk by more than ``travel`` (m): within :func:`interaction_end` plus ``travel`` if it
    ``adheres``, within contact plus ``travel`` if not (radii change only where the list is
    rebuilt)."""
    end = interaction_end(radius_sum, outer_sum) if adheres else radius_sum
    reach = (end + travel) * (1.0 + 1e-9)
    return dsq < reach * reach
