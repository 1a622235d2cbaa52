"""Monotone warpings of the observed values before the GP sees them.

A GP with a stationary kernel and Gaussian noise models best values that are roughly normally
distributed. Many objectives are not: Rosenbrock's values span five decades over its domain,
and a few very bad designs then set the standardized scale, so that every good design looks
alike to the model. A monotone warping keeps the order of the designs (the best design stays
the best) and spreads the values the model has to tell apart.

``WARPINGS``:
- ``none``: the values as observed.
- ``power``: standardized values through the Yeo-Johnson power transform (Yeo & Johnson 2000,
  "A new family of power transformations to improve normality or symmetry"), its exponent
  fitted by maximum likelihood (``scipy.stats.yeojohnson``), as HEBO does (Cowen-Rivers et
  al. 2022, "HEBO: pushing the limits of sample-efficient hyper-parameter optimisation").
- ``copula``: each value replaced by the normal quantile of its rank, Phi^-1((r - 1/2) / n),
  ties sharing their mean rank (the Gaussian copula transform of Salinas et al. 2020, "A
  quantile-based approach for hyperparameter transfer learning"): the good designs are spread
  evenly whatever the scale of their values, and the magnitudes are not used.

The warped values are what the model fits and what the acquisition's incumbent is taken from;
the values a study records and reports are never warped.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtri
from scipy.stats import rankdata, yeojohnson

WARPINGS = ("none", "power", "copula")

_EXPONENT_BOUNDS = (-2.0, 4.0)
"""Range of the Yeo-Johnson exponent: beyond it a few points can make the warping extreme."""


def warp_values(values: np.ndarray, warping: str) -> np.ndarray:
    """``values`` (n,) through ``warping`` (one of :data:`WARPINGS`), order preserved, shape (n,)."""
    values = np.asarray(values, dtype=float).reshape(-1)
    if warping not in WARPINGS:
        raise ValueError(f"unknown warping {warping!r}")
    if warping == "none" or values.size < 3 or values.min() == values.max():
        return values
    if warping == "copula":
        return ndtri((rankdata(values) - 0.5) / values.size)
    with np.errstate(all="ignore"):
        spread = values.std()
    if not 0 < spread < np.inf:
        return values  # too narrow or too wide to standardize
    z = (values - values.mean()) / spread
    try:
        _, exponent = yeojohnson(z)
    except (ValueError, FloatingPointError):
        return values  # no maximum-likelihood exponent: leave the values as they are
    with np.errstate(all="ignore"):
        warped = yeojohnson(z, lmbda=float(np.clip(exponent, *_EXPONENT_BOUNDS)))
    return warped if np.all(np.isfinite(warped)) else values
