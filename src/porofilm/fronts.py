"""Pareto fronts of several objectives: which points no other dominates, and the hypervolume.

Values are (n, m) arrays in the objectives' own units with one direction ("maximize" or
"minimize") per column. Shared by the optimizer (its samplers and loop) and the analysis
(the report's front and hypervolume against evaluations), neither of which imports the other.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

MIN_RANGE = 1e-7
"""The smallest range of an objective over a front that :func:`reference_point` scales by."""


def maximization_signs(directions: Sequence[str]) -> np.ndarray:
    """(m,) +1 for each maximized objective, -1 for each minimized one."""
    return np.array([1.0 if d == "maximize" else -1.0 for d in directions])


def dominates(a, b, directions: Sequence[str]) -> bool:
    """Whether value row ``a`` (m,) dominates ``b`` (m,): as good in every objective and
    better in one (False where ``b`` has a nan)."""
    signs = maximization_signs(directions)
    a, b = np.asarray(a, dtype=float) * signs, np.asarray(b, dtype=float) * signs
    return bool(np.all(np.isfinite(b)) and np.all(a >= b) and np.any(a > b))


def non_dominated(values, directions: Sequence[str]) -> np.ndarray:
    """(n,) booleans: the rows of ``values`` (n, m) that no other row dominates (at least as
    good in every objective and better in one); equal rows are all kept."""
    signs = maximization_signs(directions)
    y = np.asarray(values, dtype=float).reshape(-1, signs.size) * signs
    return np.array([not np.any(np.all(y >= p, axis=1) & np.any(y > p, axis=1)) for p in y], dtype=bool)


def hypervolume(values, reference_point: Sequence[float], directions: Sequence[str]) -> float:
    """Hypervolume dominated by ``values`` (n, m) over ``reference_point`` (m,), both in the
    objectives' own units, with ``directions`` "maximize" or "minimize" per objective; points
    not better than the reference point in every objective add nothing."""
    import torch
    from botorch.utils.multi_objective.hypervolume import Hypervolume

    signs = maximization_signs(directions)
    y = np.asarray(values, dtype=float).reshape(-1, signs.size) * signs
    ref = np.asarray(reference_point, dtype=float) * signs
    y = y[(y > ref).all(axis=1)]
    if y.shape[0] == 0:
        return 0.0
    front = y[non_dominated(y, ["maximize"] * signs.size)]
    return float(Hypervolume(torch.as_tensor(ref, dtype=torch.float64)).compute(torch.as_tensor(front, dtype=torch.float64)))


def hypervolume_history(values, reference_point: Sequence[float], directions: Sequence[str]) -> np.ndarray:
    """(n,) the hypervolume of the first 1, 2, ..., n rows of ``values`` (n, m)."""
    values = np.asarray(values, dtype=float).reshape(-1, len(directions))
    return np.array([hypervolume(values[: i + 1], reference_point, directions) for i in range(len(values))])


def reference_point(values, directions: Sequence[str], margin: float = 0.1) -> np.ndarray:
    """(m,) the reference point inferred from ``values`` (n >= 1, m) when none is given, the
    rule of Ishibuchi et al. (2011) as BoTorch's ``infer_reference_point`` applies it: from the
    non-dominated rows, their nadir moved ``margin`` of the front's range further out in each
    objective (a range below 1e-7 counts as 1e-7); a front of one point moves ``margin`` of its
    own magnitude. In the objectives' own units."""
    signs = maximization_signs(directions)
    y = np.asarray(values, dtype=float).reshape(-1, signs.size) * signs
    if y.shape[0] == 0:
        raise ValueError("a reference point needs at least one row of values")
    front = y[non_dominated(y, ["maximize"] * signs.size)]
    if front.shape[0] == 1:
        point = front[0] - margin * np.maximum(np.abs(front[0]), MIN_RANGE)
    else:
        nadir = front.min(axis=0)
        point = nadir - margin * np.maximum(front.max(axis=0) - nadir, MIN_RANGE)
    return point * signs


def recorded_reference_point(point: Sequence[float] | None) -> str:
    """How a study records its reference point (a user attr): "X,Y,..." in the objectives' units,
    or "inferred" when none was given (:func:`reference_point` then)."""
    return "inferred" if point is None else ",".join(repr(float(v)) for v in point)


def given_reference_point(recorded, m: int) -> np.ndarray | None:
    """(m,) the point a study recorded with :func:`recorded_reference_point`, or None when it
    was inferred (or the record is missing or not m numbers)."""
    parts = str(recorded or "inferred").split(",")
    return np.array([float(v) for v in parts]) if len(parts) == m and recorded != "inferred" else None

