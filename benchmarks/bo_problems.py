"""The test problems of the Bayesian-optimization suite (benchmarks/bench_bo_suite.py), minimized.

Sixteen problems of the standard BO literature in 2 to 8 dimensions (formulas and usual
domains as in Surjanovic & Bingham's Virtual Library of Simulation Experiments), continuous
and mixed-integer, deterministic and noisy, split into two fixed halves:

- ``TUNING``: the problems on which porofilm's defaults may be chosen;
- ``REPORTING``: the problems on which they are reported, never used to choose anything.

``SECOND_TUNING`` adds four fresh problems to the tuning side for a later round.

The split was fixed in this file before any method was run on either half. Each half holds
continuous and mixed-integer, deterministic and noisy problems, from 2 to 6 (tuning) or 8
(reporting) dimensions. ``OWN`` are porofilm's four built-in test objectives (Branin,
Hartmann6, Branin-MI, noisy Hartmann6), on which the earlier defaults were chosen: reported
too, but neither half.

A mixed-integer problem turns its first input into an integer axis of 11 to 16 values, like
N_unit: ``n`` in {0, ..., count - 1} maps to x0 = low + n (high - low) / (count - 1). Where the
grid holds the continuous optimum's x0 the minimum is the continuous one; otherwise it is
found by enumerating the integer values (exact for separable functions, multi-start
L-BFGS-B over the continuous inputs otherwise). A noisy problem adds Gaussian noise of a
fixed standard deviation (objective units) drawn from the evaluation's seed; regret is
always measured on the noise-free value.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from porofilm.optimize.space import DesignSpace, FloatParam, IntParam
from porofilm.optimize.benchmark_problems import BENCHMARK_OBJECTIVES, BenchmarkObjective, objective_minimum, objective_space

Function = Callable[[np.ndarray], np.ndarray]
"""x of shape (..., d) -> values of shape (...)."""


# -- the functions (vectorized over leading axes) ---------------------------------------------
def ackley(x):
    """Ackley (a = 20, b = 0.2, c = 2 pi); minimum 0 at x = 0."""
    d = x.shape[-1]
    return (-20.0 * np.exp(-0.2 * np.sqrt(np.sum(x**2, -1) / d)) - np.exp(np.sum(np.cos(2 * np.pi * x), -1) / d)
            + 20.0 + math.e)


def levy(x):
    """Levy; minimum 0 at x = 1."""
    w = 1 + (x - 1) / 4
    head = np.sin(np.pi * w[..., 0]) ** 2
    middle = np.sum((w[..., :-1] - 1) ** 2 * (1 + 10 * np.sin(np.pi * w[..., :-1] + 1) ** 2), -1)
    tail = (w[..., -1] - 1) ** 2 * (1 + np.sin(2 * np.pi * w[..., -1]) ** 2)
    return head + middle + tail


def rosenbrock(x):
    """Rosenbrock; minimum 0 at x = 1."""
    return np.sum(100 * (x[..., 1:] - x[..., :-1] ** 2) ** 2 + (1 - x[..., :-1]) ** 2, -1)


def styblinski_tang(x):
    """Styblinski-Tang, sum of (x^4 - 16 x^2 + 5 x) / 2; minimum -39.166 d at x = -2.9035."""
    return 0.5 * np.sum(x**4 - 16 * x**2 + 5 * x, -1)


def michalewicz(x, m=10):
    """Michalewicz with steepness m = 10 (separable: each term is minimized on its own)."""
    i = np.arange(1, x.shape[-1] + 1)
    return -np.sum(np.sin(x) * np.sin(i * x**2 / np.pi) ** (2 * m), -1)


def griewank(x):
    """Griewank; minimum 0 at x = 0."""
    i = np.arange(1, x.shape[-1] + 1)
    return np.sum(x**2, -1) / 4000 - np.prod(np.cos(x / np.sqrt(i)), -1) + 1


def six_hump_camel(x):
    """Six-hump camel on (x0, x1); minimum -1.0316 at (+-0.0898, -+0.7126)."""
    a, b = x[..., 0], x[..., 1]
    return (4 - 2.1 * a**2 + a**4 / 3) * a**2 + a * b + (-4 + 4 * b**2) * b**2


_H3_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])
_H3_A = np.array([[3.0, 10, 30], [0.1, 10, 35], [3.0, 10, 30], [0.1, 10, 35]])
_H3_P = 1e-4 * np.array([[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]])


def hartmann3(x):
    """Hartmann 3; minimum -3.86278 at (0.1146, 0.5556, 0.8525)."""
    inner = np.sum(_H3_A * (x[..., None, :] - _H3_P) ** 2, -1)
    return -np.sum(_H3_ALPHA * np.exp(-inner), -1)


_SHEKEL_BETA = 0.1 * np.array([1, 2, 2, 4, 4, 6, 3, 7, 5, 5])
_SHEKEL_C = np.array([[4, 1, 8, 6, 3, 2, 5, 8, 6, 7], [4, 1, 8, 6, 7, 9, 3, 1, 2, 3.6],
                      [4, 1, 8, 6, 3, 2, 5, 8, 6, 7], [4, 1, 8, 6, 7, 9, 3, 1, 2, 3.6]], dtype=float).T


def shekel(x):
    """Shekel with m = 10 on [0, 10]^4; minimum -10.5364 near x = 4."""
    return -np.sum(1.0 / (np.sum((x[..., None, :] - _SHEKEL_C) ** 2, -1) + _SHEKEL_BETA), -1)


def dixon_price(x):
    """Dixon-Price; minimum 0 at x_i = 2^(-(2^i - 2) / 2^i), i = 1..d."""
    i = np.arange(2, x.shape[-1] + 1)
    return (x[..., 0] - 1) ** 2 + np.sum(i * (2 * x[..., 1:] ** 2 - x[..., :-1]) ** 2, -1)


def rastrigin(x):
    """Rastrigin; minimum 0 at x = 0."""
    return 10.0 * x.shape[-1] + np.sum(x**2 - 10.0 * np.cos(2 * np.pi * x), -1)


def zakharov(x):
    """Zakharov; minimum 0 at x = 0."""
    weighted = np.sum(0.5 * np.arange(1, x.shape[-1] + 1) * x, -1)
    return np.sum(x**2, -1) + weighted**2 + weighted**4


def powell(x):
    """Powell (d a multiple of 4); minimum 0 at x = 0."""
    a, b, c, d = (x[..., k::4] for k in range(4))
    return np.sum((a + 10 * b) ** 2 + 5 * (c - d) ** 2 + (b - 2 * c) ** 4 + 10 * (a - d) ** 4, -1)


# -- problems ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Problem:
    """A minimized test problem on a box.

    function: the noise-free function of x (..., d) in the box's coordinates.
    bounds: (low, high) of each input; int_count: values of the integer axis x0 (0: none).
    noise_std: standard deviation of the Gaussian noise added to each evaluation (0: none).
    known_minimum: the noise-free minimum when the problem's optimum lies on its grid
        (None: found by :meth:`minimum`); separable: the function is a sum of one-input
        terms, so that its minimum over the grid is found term by term.
    """

    name: str
    function: Function
    bounds: tuple[tuple[float, float], ...]
    int_count: int = 0
    noise_std: float = 0.0
    known_minimum: float | None = None
    separable: bool = False

    @property
    def dim(self) -> int:
        return len(self.bounds)

    @property
    def noisy(self) -> bool:
        return self.noise_std > 0

    @property
    def space(self) -> DesignSpace:
        """n (integer, 0..int_count - 1) then x1.. (float) for mixed problems, else x0.."""
        params = [FloatParam(f"x{i}", float(lo), float(hi)) for i, (lo, hi) in enumerate(self.bounds)]
        if self.int_count:
            params[0] = IntParam("n", 0, self.int_count - 1)
        return DesignSpace(tuple(params))

    def point(self, design: Mapping[str, float]) -> np.ndarray:
        """The design's x of shape (d,) in the box's coordinates."""
        x = [float(design[f"x{i}"]) for i in range(1, self.dim)]
        return np.array([self._grid()[int(design["n"])] if self.int_count else float(design["x0"]), *x])

    def _grid(self) -> np.ndarray:
        low, high = self.bounds[0]
        return np.linspace(low, high, self.int_count)

    def noise_free(self, design: Mapping[str, float]) -> float:
        return float(self.function(self.point(design)))

    def __call__(self, design: Mapping[str, float], seed: int) -> float:
        value = self.noise_free(design)
        if self.noisy:
            value += self.noise_std * float(np.random.default_rng(seed).standard_normal())
        return value

    @functools.cached_property
    def minimum(self) -> float:
        """The noise-free minimum over the problem's designs (integer axis on its grid)."""
        if self.known_minimum is not None:
            return self.known_minimum
        if self.separable:
            return float(sum(_minimum_1d(self.function, self.dim, i, self.bounds[i],
                                         self._grid() if (i == 0 and self.int_count) else None)
                             for i in range(self.dim)))
        return _multistart_minimum(self)


def _minimum_1d(function, dim, axis, bounds, grid) -> float:
    """The smallest value of the separable function's term in ``axis`` (others held at 0's term)."""
    def term(t):
        x = np.zeros((np.size(t), dim))
        x[:, axis] = t
        base = np.zeros((1, dim))
        return function(x) - function(base)
    base_value = float(function(np.zeros((1, dim)))[0]) / dim  # the zero point's share, added back once per term
    if grid is not None:
        return float(term(grid).min()) + base_value
    t = np.linspace(*bounds, 20001)
    best = t[int(np.argmin(term(t)))]
    step = (bounds[1] - bounds[0]) / 20000
    result = minimize(lambda z: float(term(z)[0]), [best], method="L-BFGS-B",
                      bounds=[(max(bounds[0], best - step), min(bounds[1], best + step))])
    return float(result.fun) + base_value


def _multistart_minimum(problem: Problem) -> float:
    """The minimum by multi-start L-BFGS-B over the continuous inputs, each integer value in turn."""
    cont = list(range(1, problem.dim)) if problem.int_count else list(range(problem.dim))
    heads = problem._grid() if problem.int_count else [None]
    lows = np.array([problem.bounds[i][0] for i in cont])
    highs = np.array([problem.bounds[i][1] for i in cont])
    starts = lows + qmc.Sobol(len(cont), scramble=True, seed=0).random(256) * (highs - lows)
    best = math.inf
    for head in heads:
        def f(z, head=head):
            x = np.concatenate([[head], z]) if head is not None else z
            return float(problem.function(x))
        ranked = sorted(starts, key=f)[:16]
        for z0 in ranked:
            result = minimize(f, z0, method="L-BFGS-B", bounds=list(zip(lows, highs, strict=True)))
            best = min(best, float(result.fun))
    return best


def _box(d, low, high):
    return tuple((float(low), float(high)) for _ in range(d))


TUNING: tuple[Problem, ...] = (
    Problem("levy-3", levy, _box(3, -10, 10), known_minimum=0.0),
    Problem("rosenbrock-4", rosenbrock, _box(4, -5, 10), known_minimum=0.0),
    Problem("hartmann-3", hartmann3, _box(3, 0, 1), known_minimum=-3.862782147820756),
    Problem("six-hump-camel", six_hump_camel, ((-3.0, 3.0), (-2.0, 2.0)), known_minimum=-1.031628453489877),
    Problem("styblinski-tang-mi-4", styblinski_tang, _box(4, -5, 5), int_count=11, separable=True),
    Problem("ackley-mi-3-noisy", ackley, ((-7.0, 7.0), (-5.0, 10.0), (-5.0, 10.0)), int_count=15, noise_std=0.5,
            known_minimum=0.0),
    Problem("shekel-4-noisy", shekel, _box(4, 0, 10), noise_std=0.5),
    Problem("griewank-mi-6", griewank, ((-7.0, 7.0), *_box(5, -10, 10)), int_count=15, known_minimum=0.0),
)
REPORTING: tuple[Problem, ...] = (
    Problem("ackley-4", ackley, _box(4, -5, 10), known_minimum=0.0),
    Problem("michalewicz-3", michalewicz, _box(3, 0, math.pi), separable=True),
    Problem("styblinski-tang-8", styblinski_tang, _box(8, -5, 5), separable=True),
    Problem("levy-2-noisy", levy, _box(2, -10, 10), noise_std=0.3, known_minimum=0.0),
    Problem("levy-mi-5", levy, ((-5.0, 10.0), *_box(4, -10, 10)), int_count=16, known_minimum=0.0),
    Problem("rosenbrock-mi-3-noisy", rosenbrock, ((-2.0, 3.0), (-2.0, 3.0), (-2.0, 3.0)), int_count=16,
            noise_std=1.0, known_minimum=0.0),
    Problem("hartmann-mi-3-noisy", hartmann3, _box(3, 0, 1), int_count=15, noise_std=0.1),
    Problem("camel-mi-2-noisy", six_hump_camel, ((-3.0, 3.0), (-2.0, 2.0)), int_count=13, noise_std=0.1),
)


@dataclass(frozen=True)
class OwnProblem:
    """One of porofilm's built-in test objectives, seen as a :class:`Problem`."""

    name: str

    @property
    def space(self) -> DesignSpace:
        return objective_space(self.name)

    @property
    def noisy(self) -> bool:
        return BenchmarkObjective(self.name).noisy

    @property
    def minimum(self) -> float:
        return objective_minimum(self.name)

    def noise_free(self, design):
        return BenchmarkObjective(self.name).noise_free(design)

    def __call__(self, design, seed):
        return BenchmarkObjective(self.name)(design, seed)


OWN: tuple[OwnProblem, ...] = tuple(OwnProblem(name) for name in BENCHMARK_OBJECTIVES)
SECOND_TUNING: tuple[Problem, ...] = (
    Problem("dixon-price-4", dixon_price, _box(4, -10, 10), known_minimum=0.0),
    Problem("rastrigin-mi-3", rastrigin, _box(3, -5.12, 5.12), int_count=11, known_minimum=0.0, separable=True),
    Problem("zakharov-5-noisy", zakharov, _box(5, -5, 10), noise_std=1.0, known_minimum=0.0),
    Problem("powell-mi-4-noisy", powell, _box(4, -4, 5), int_count=10, noise_std=0.5, known_minimum=0.0),
)
"""Four problems added to the tuning side after four rounds of tuning on ``TUNING``, fixed here
before any method ran on them: fresh problems for a fifth round (docs/optimize.md), continuous,
mixed-integer (grids holding the optimum), noisy and both, in 3 to 5 dimensions."""
HALVES: dict[str, tuple] = {"tuning": TUNING, "second-tuning": SECOND_TUNING, "reporting": REPORTING, "own": OWN}
PROBLEMS: dict[str, Problem | OwnProblem] = {p.name: p for half in HALVES.values() for p in half}


def half_of(name: str) -> str:
    """"tuning", "second-tuning", "reporting" or "own"."""
    return next(half for half, problems in HALVES.items() if any(p.name == name for p in problems))
