"""Test doubles for the simulator tests."""

from dataclasses import dataclass

import numpy as np
import pytest


@dataclass(frozen=True)
class ConstantReport:
    iterations: int = 0
    converged: bool = True
    mean_substrate: float = 1e-4
    mean_oxygen: float = 1e-4


class ConstantField:
    """Nutrient field held at fixed concentrations (the 'uniform' mode's behaviour)."""

    def __init__(self, shape, substrate=1e-4, oxygen=1e-4):
        self.substrate = np.full(shape, substrate)
        self.oxygen = np.full(shape, oxygen)
        self.updates = 0

    def update(self, het_density, biomass_present):
        self.updates += 1
        return ConstantReport(mean_substrate=float(self.substrate.mean()), mean_oxygen=float(self.oxygen.mean()))

    def state(self):
        return {"substrate": self.substrate.copy(), "oxygen": self.oxygen.copy()}

    def restore(self, state):
        self.substrate = state["substrate"].copy()
        self.oxygen = state["oxygen"].copy()


@pytest.fixture
def constant_field():
    return ConstantField
