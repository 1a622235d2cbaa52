"""Built-in benchmark objectives (minimized) for checking the optimizer in seconds.

- ``branin``: Branin-Hoo on x0 in [-5, 10], x1 in [0, 15]; minimum 0.397887 at three points
  (Dixon & Szego 1978; the form of Surjanovic & Bingham's Virtual Library of Simulation
  Experiments).
- ``hartmann6``: the six-dimensional Hartmann function on [0, 1]^6; minimum -3.32237.
- ``branin-mi``: a mixed-integer Branin shaped like the scaffold families' spaces:
  n_unit an integer in 1..15 and d_bar in [0, 15], with x0 = n_unit - 6 and x1 = d_bar.
  Its minimum, 10 (1 - 1/(8 pi)) cos(3) + 10 = 0.494, lies at n_unit = 3 and n_unit = 9.
- ``hartmann6-noisy``: Hartmann6 plus Gaussian noise of standard deviation 0.15 drawn from
  the evaluation's seed.
- ``branin-currin``: two objectives on [0, 1]^2 for studies of several objectives
  (:data:`SEVERAL_OBJECTIVES`), both minimized: ``branin``, Branin-Hoo at (15 x0 - 5, 15 x1),
  and ``currin``, Currin's exponential function (Currin et al. 1991); its value is branin.

Every objective follows the protocol of :mod:`porofilm.evaluation` and is picklable.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from porofilm.evaluation import EvaluationResult
from porofilm.optimize.space import DesignSpace, FloatParam, IntParam
from porofilm.validation import check_choice

BENCHMARK_OBJECTIVES = ("branin", "hartmann6", "branin-mi", "hartmann6-noisy")
SEVERAL_OBJECTIVES = {"branin-currin": ("branin", "currin")}
"""Benchmarks of several objectives: name -> the quantities each evaluation gives."""
ALL_BENCHMARKS = BENCHMARK_OBJECTIVES + tuple(SEVERAL_OBJECTIVES)
HARTMANN6_NOISE_STD = 0.15

_HARTMANN_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])
_HARTMANN_A = np.array(
    [
        [10, 3, 17, 3.5, 1.7, 8],
        [0.05, 10, 17, 0.1, 8, 14],
        [3, 3.5, 1.7, 10, 17, 8],
        [17, 8, 0.05, 10, 0.1, 14],
    ]
)
_HARTMANN_P = 1e-4 * np.array(
    [
        [1312, 1696, 5569, 124, 8283, 5886],
        [2329, 4135, 8307, 3736, 1004, 9991],
        [2348, 1451, 3522, 2883, 3047, 6650],
        [4047, 8828, 8732, 5743, 1091, 381],
    ]
)


def branin(x0: np.ndarray | float, x1: np.ndarray | float) -> np.ndarray | float:
    """Branin-Hoo f(x0, x1) = (x1 - b x0^2 + c x0 - r)^2 + s (1 - t) cos(x0) + s."""
    b, c, r, s, t = 5.1 / (4 * math.pi**2), 5 / math.pi, 6.0, 10.0, 1 / (8 * math.pi)
    return (x1 - b * x0**2 + c * x0 - r) ** 2 + s * (1 - t) * np.cos(x0) + s


def hartmann6(x: np.ndarray) -> np.ndarray | float:
    """Hartmann6 f(x) = -sum_i alpha_i exp(-sum_j A_ij (x_j - P_ij)^2), x of shape (..., 6)."""
    x = np.asarray(x, dtype=float)
    inner = np.sum(_HARTMANN_A * (x[..., None, :] - _HARTMANN_P) ** 2, axis=-1)
    return -np.sum(_HARTMANN_ALPHA * np.exp(-inner), axis=-1)


def currin(x0: float, x1: float) -> float:
    """Currin's exponential function on [0, 1]^2 (1 at x1 = 0)."""
    decay = 1.0 - math.exp(-0.5 / x1) if x1 > 0 else 1.0
    return decay * (2300 * x0**3 + 1900 * x0**2 + 2092 * x0 + 60) / (100 * x0**3 + 500 * x0**2 + 4 * x0 + 20)


BRANIN_MINIMUM = 0.397887357729739
HARTMANN6_MINIMUM = -3.322368011391339
BRANIN_MI_MINIMUM = 10 * (1 - 1 / (8 * math.pi)) * math.cos(3.0) + 10


def objective_space(name: str) -> DesignSpace:
    """The design space of a built-in benchmark objective."""
    check_choice("objective", name, ALL_BENCHMARKS)
    if name == "branin-currin":
        return DesignSpace((FloatParam("x0", 0.0, 1.0), FloatParam("x1", 0.0, 1.0)))
    if name == "branin":
        return DesignSpace((FloatParam("x0", -5.0, 10.0), FloatParam("x1", 0.0, 15.0)))
    if name == "branin-mi":
        return DesignSpace((IntParam("n_unit", 1, 15), FloatParam("d_bar", 0.0, 15.0)))
    return DesignSpace(tuple(FloatParam(f"x{i}", 0.0, 1.0) for i in range(6)))


def objective_minimum(name: str) -> float:
    """The known global minimum of a benchmark objective (noise-free)."""
    check_choice("objective", name, BENCHMARK_OBJECTIVES)
    return {
        "branin": BRANIN_MINIMUM,
        "branin-mi": BRANIN_MI_MINIMUM,
        "hartmann6": HARTMANN6_MINIMUM,
        "hartmann6-noisy": HARTMANN6_MINIMUM,
    }[name]


@dataclass(frozen=True)
class BenchmarkObjective:
    """A built-in benchmark objective by name; ``noise_free(params)`` omits the noise."""

    __test__ = False  # not a pytest test class

    name: str

    def __post_init__(self) -> None:
        check_choice("objective", self.name, ALL_BENCHMARKS)

    @property
    def noisy(self) -> bool:
        return self.name == "hartmann6-noisy"

    def noise_free(self, params: Mapping[str, float]) -> float:
        if self.name == "branin-currin":
            return float(branin(15.0 * params["x0"] - 5.0, 15.0 * params["x1"]))
        if self.name == "branin":
            return float(branin(params["x0"], params["x1"]))
        if self.name == "branin-mi":
            return float(branin(params["n_unit"] - 6.0, params["d_bar"]))
        return float(hartmann6(np.array([params[f"x{i}"] for i in range(6)])))

    def __call__(self, params: Mapping[str, float], seed: int) -> float | EvaluationResult:
        if self.name in SEVERAL_OBJECTIVES:
            value = self.noise_free(params)
            return EvaluationResult(value, quantities={"branin": value, "currin": currin(params["x0"], params["x1"])})
        value = self.noise_free(params)
        if self.noisy:
            value += HARTMANN6_NOISE_STD * float(np.random.default_rng(seed).standard_normal())
        return value
