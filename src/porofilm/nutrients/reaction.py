"""Monod uptake of substrate and oxygen by heterotrophs (SPEC section 2).

r1 = mu_max * S/(Ks_S + S) * O/(Ks_O + O) (1/s), with each factor c/(K + c) taken as 0 for
c <= 0 and as 1 for c > 0 when K = 0. Reaction terms (kg/m^3/s), X the HET mass density:
R_S = -(1/Y_HET) r1 X and R_O = -((1 - Y_HET - Y_EPS)/Y_HET) r1 X - m_s O/(Ks_O + O) X
(the maintenance term is NUFEB v1's, fix kinetics/growth/monod; it vanishes for m_s = 0).
"""

from __future__ import annotations

import numpy as np

from porofilm.params import MonodParams


def saturation(c: np.ndarray, half_saturation: float) -> np.ndarray:
    """Monod factor c/(K + c), 0 where c <= 0 (dimensionless, shape of ``c``)."""
    c = np.asarray(c, dtype=np.float64)
    positive = c > 0
    if half_saturation == 0.0:
        return positive.astype(np.float64)
    return np.where(positive, c / (half_saturation + np.where(positive, c, 0.0)), 0.0)


def saturation_derivative(c: np.ndarray, half_saturation: float) -> np.ndarray:
    """d/dc of :func:`saturation` for c > 0: K/(K + c)^2 (m^3/kg); 0 where c <= 0 or K = 0."""
    c = np.asarray(c, dtype=np.float64)
    if half_saturation == 0.0:
        return np.zeros_like(c)
    cp = np.maximum(c, 0.0)
    return np.where(c > 0, half_saturation / (half_saturation + cp) ** 2, 0.0)


def growth_rate(substrate: np.ndarray, oxygen: np.ndarray, monod: MonodParams) -> np.ndarray:
    """Specific growth rate r1 (1/s), elementwise."""
    return (
        monod.mu_max_per_s
        * saturation(substrate, monod.ks_substrate_kg_m3)
        * saturation(oxygen, monod.ks_oxygen_kg_m3)
    )


def reaction_terms(
    substrate: np.ndarray, oxygen: np.ndarray, het_density: np.ndarray, monod: MonodParams
) -> tuple[np.ndarray, np.ndarray]:
    """(R_S, R_O) in kg/m^3/s (<= 0), elementwise over arrays of one shape.

    ``het_density`` is the HET mass per volume (kg/m^3).
    """
    r1 = growth_rate(substrate, oxygen, monod)
    r_s = -monod.substrate_per_growth * r1 * het_density
    r_o = -monod.oxygen_per_growth * r1 * het_density
    if monod.maintenance_per_s > 0:
        r_o = r_o - monod.maintenance_per_s * saturation(oxygen, monod.ks_oxygen_kg_m3) * het_density
    return r_s, r_o
