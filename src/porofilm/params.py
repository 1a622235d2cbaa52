"""Frozen, validated parameter objects shared by the simulator's biology and nutrients.

All values are SI (m, s, kg, kg/m^3). Defaults are NUFEB v1's as used by the seed study
(Li et al. 2019, PLOS Comput Biol; Zhai & Yeo 2023).
"""

from __future__ import annotations

from dataclasses import dataclass

from porofilm.validation import check_non_negative, check_positive, check_range


@dataclass(frozen=True)
class MonodParams:
    """Monod kinetics of heterotrophs (HET) growing on substrate S and oxygen O.

    Specific growth rate (1/s): r1 = mu_max * S/(Ks_S + S) * O/(Ks_O + O), with the oxygen
    factor equal to 1 when Ks_O = 0. Net HET growth g0 = r1 - decay - maintenance;
    EPS shell growth g1 = (yield_eps / yield_het) * r1.
    Reaction terms (kg/m^3/s) with X the HET mass density (kg/m^3):
    R_S = -(1/yield_het) r1 X and R_O = -((1 - yield_het - yield_eps)/yield_het) r1 X.
    """

    mu_max_per_s: float = 2.8e-4
    ks_substrate_kg_m3: float = 3.5e-5
    ks_oxygen_kg_m3: float = 0.0
    yield_het: float = 0.61
    yield_eps: float = 0.18
    decay_per_s: float = 0.0
    maintenance_per_s: float = 0.0

    def __post_init__(self) -> None:
        check_positive("growth.mu_max_per_s", self.mu_max_per_s, "1/s")
        check_non_negative("growth.ks_substrate_kg_m3", self.ks_substrate_kg_m3, "kg/m^3")
        check_non_negative("growth.ks_oxygen_kg_m3", self.ks_oxygen_kg_m3, "kg/m^3")
        check_range("growth.yield_het", self.yield_het, 1e-6, 1.0)
        check_range("growth.yield_eps", self.yield_eps, 0.0, 1.0 - self.yield_het)
        check_non_negative("growth.decay_per_s", self.decay_per_s, "1/s")
        check_non_negative("growth.maintenance_per_s", self.maintenance_per_s, "1/s")

    @property
    def substrate_per_growth(self) -> float:
        """kg of substrate consumed per kg of HET grown: 1 / Y_HET."""
        return 1.0 / self.yield_het

    @property
    def oxygen_per_growth(self) -> float:
        """kg of oxygen consumed per kg of HET grown: (1 - Y_HET - Y_EPS) / Y_HET."""
        return (1.0 - self.yield_het - self.yield_eps) / self.yield_het
