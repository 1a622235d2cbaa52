"""What an objective returns to the optimizer: a value and what to record beside it.

An objective is any callable ``objective(params, seed) -> float | EvaluationResult`` where
``params`` maps parameter names (e.g. ``"n_unit"``, ``"d_bar"``) to values and ``seed`` is the
integer seed the caller chose for this evaluation. The optimizer records ``info`` on the trial
(e.g. the run directory, particle counts, wall time); it never looks inside the simulator.

A study of several objectives names them: its values are taken by name from the result's
``quantities`` (e.g. ``n_bio`` from the run, ``solid_fraction`` from the geometry), and so are
the quantities its outcome constraints bound.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

ParamValue = int | float
InfoValue = str | int | float | bool


@dataclass(frozen=True)
class EvaluationResult:
    """One evaluated design.

    value: the objective (for the design families: N_bio, particles in the objective region).
    info: flat JSON-serializable details to record with the trial.
    quantities: named numbers of the evaluated design (run observables such as ``n_bio``,
        geometry such as ``solid_fraction`` or ``min_feature_m`` in m), recorded with the
        trial; a study of several objectives takes its values from them by name.
    """

    value: float
    info: Mapping[str, InfoValue] = field(default_factory=dict)
    quantities: Mapping[str, float] = field(default_factory=dict)


Objective = Callable[[Mapping[str, ParamValue], int], "float | EvaluationResult"]


def as_evaluation_result(outcome: float | EvaluationResult) -> EvaluationResult:
    """Wrap a bare number returned by an objective into an EvaluationResult."""
    if isinstance(outcome, EvaluationResult):
        return outcome
    return EvaluationResult(value=float(outcome))
