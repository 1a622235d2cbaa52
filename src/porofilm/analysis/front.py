"""A study of several objectives as figure data: its front, its hypervolume against
evaluations, the designs on the front drawn, and those that dominate a single-objective optimum.

The analysis knows no geometry: pictures of designs and the quantities of a design a study
did not record come from a ``geometry`` object the caller passes
(:class:`porofilm.objective.FamilyGeometry`), with ``slice(family, design)`` -> the fields of
a :class:`DesignSlice` and ``quantities(family, design)`` -> name -> value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from porofilm.analysis.trace import StudyTrace
from porofilm.fronts import dominates, given_reference_point, hypervolume_history, non_dominated, reference_point


@dataclass(frozen=True)
class DesignSlice:
    """A design cut by a plane: solid (n_v, n_h) booleans (True: scaffold), extent_um
    (h_low, h_high, v_low, v_high) of the image in um, and what the cut is (e.g. "z = 25 um")."""

    solid: np.ndarray
    extent_um: tuple[float, float, float, float]
    plane: str


@dataclass(frozen=True)
class Optimum:
    """A single-objective study's best design: the study's name, its trial number, its design
    and its values of the front's objectives (m,) (nan where unknown)."""

    study: str
    trial: int
    design: dict
    values: np.ndarray


@dataclass(frozen=True)
class FrontData:
    """What the report shows of a study of several objectives.

    names, directions: the m objectives; values: (n, m) of the completed trials in
    evaluation order; trial_numbers: (n,); feasible: (n,) whether the outcome constraints
    hold; front: indices of the feasible non-dominated trials, sorted by the first objective;
    reference_point: (m,), the study's (:func:`study_reference_point`);
    hypervolume: (n,) of the feasible trials among the first 1..n; optimum: the
    single-objective optimum compared against (or None) and dominating: indices of the
    trials that dominate it.
    """

    study: str
    names: tuple[str, ...]
    directions: tuple[str, ...]
    values: np.ndarray
    trial_numbers: np.ndarray
    feasible: np.ndarray
    front: np.ndarray
    reference_point: np.ndarray
    hypervolume: np.ndarray
    optimum: Optimum | None = None
    dominating: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))


def single_objective_optimum(trace: StudyTrace, names: tuple[str, ...], geometry=None) -> Optimum:
    """The best trial of a single-objective study, with its values of ``names``: its
    objective for the name the study optimized (N_bio for a family study), else its recorded
    quantity, else ``geometry.quantities`` of its design, else nan."""
    index = trace.best_index()
    design = trace.design_of(index)
    recorded = dict(trace.quantities[index]) if trace.quantities else {}
    if trace.is_family_study:
        recorded.setdefault("n_bio", float(trace.objective[index]))
    missing = [name for name in names if name not in recorded]
    if missing and geometry is not None:
        known = geometry.quantities(trace.family, design)
        recorded.update({name: known[name] for name in missing if name in known})
    values = np.array([float(recorded.get(name, np.nan)) for name in names])
    return Optimum(trace.name, int(trace.trial_numbers[index]), design, values)


def study_reference_point(trace: StudyTrace, values: np.ndarray) -> np.ndarray:
    """(m,) the reference point the study's sampler was given (its ``reference_point`` attr, "X,Y,..."),
    else the one it inferred by the same rule, :func:`porofilm.fronts.reference_point`, here
    from ``values`` (n, m), the feasible trials' values."""
    given = given_reference_point(trace.attrs.get("reference_point"), len(trace.directions))
    if given is not None:
        return given
    if len(values) == 0:
        return np.full(len(trace.directions), np.nan)
    return reference_point(values, trace.directions)


def front_data(trace: StudyTrace, optimum: Optimum | None = None) -> FrontData:
    """The figure data of a study of several objectives (``trace.several``)."""
    values = np.asarray(trace.objective_values, dtype=float)
    directions = trace.directions
    feasible = np.asarray(trace.feasible, dtype=bool) if trace.feasible is not None else np.ones(len(values), bool)
    candidates = np.flatnonzero(feasible)
    on_front = candidates[non_dominated(values[candidates], directions)] if candidates.size else candidates
    front = on_front[np.argsort(values[on_front, 0], kind="stable")]
    reference = study_reference_point(trace, values[feasible] if feasible.any() else values)
    of_feasible = np.concatenate([[0.0], hypervolume_history(values[feasible], reference, directions)])
    history = of_feasible[np.cumsum(feasible)]
    dominating = np.zeros(0, dtype=int)
    if optimum is not None:
        dominating = np.array([i for i in candidates if dominates(values[i], optimum.values, directions)], dtype=int)
    return FrontData(trace.name, trace.objective_names, directions, values, np.asarray(trace.trial_numbers),
                     feasible, front, reference, history, optimum, dominating)
