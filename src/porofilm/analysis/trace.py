"""A design study as plain arrays: read from an Optuna storage or an imported CSV trace.

The study format (written by ``porofilm optimize``) keeps in the study's user attributes
``family``, ``acquisition``, ``seed``, ``steps``, ``direction``, ``objective_kind`` ("family"
for a scaffold family's simulated N_bio, "test" for a built-in test function, "custom") and
``parameters`` (the design variables' names, comma separated); each trial has the parameters
(``n_unit`` (int) and ``d_bar`` (float) for the families), the objective as its value and
user attributes such as ``seed`` and ``run_dir``. Characterization studies carry
``kind = "characterization"`` with ``fixed`` and ``sweep``. A study of several objectives
(Optuna ``directions``) keeps ``objectives`` ("NAME:DIRECTION,...") and ``constraints``
instead of ``direction``; its trials' values are those quantities, its outcome constraints
Optuna constraints (<= 0 where satisfied).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from porofilm.analysis.design_space import DesignBounds, family_bounds
from porofilm.families import family_names, is_family
from porofilm.errors import InputError
from porofilm.validation import check_choice

TRACE_COLUMNS: dict[str, tuple[str, ...]] = {
    "objective": ("objective", "n_bio", "value"),
    "n_unit": ("n_unit", "n_unit_raw"),
    "d_bar": ("d_bar",),
}


@dataclass(frozen=True)
class StudyTrace:
    """The completed trials of one study, in evaluation order.

    objective: shape (n,), the sampled objective (N_bio, particles).
    n_unit: shape (n,), integer unit cells per box side (floored when imported continuous).
    n_unit_raw: shape (n,), the value before flooring (equal to n_unit for integer studies).
    d_bar: shape (n,), dimensionless size.
    seeds, run_dirs, trial_numbers: per completed trial (None where unknown).
    n_failed: trials in state FAIL (not in the arrays).
    objective_kind: "family" (a scaffold family's N_bio), "test" (a built-in test function)
    or "custom"; parameters: the design variables' names; parameter_bounds: name ->
    (low, high, integer) of each variable where known; params: each completed trial's
    parameters (empty for imported traces, whose designs are n_unit and d_bar); failures:
    (trial number, stored error or None) of each FAIL trial. With several objectives:
    objective_names and directions (m each), objective_values (n, m), feasible (n,) whether
    each trial's outcome constraints hold, and objective, direction those of the first;
    quantities: each completed trial's numeric user attrs (n_bio, solid_fraction, ...).
    """

    name: str
    family: str
    acquisition: str
    objective: np.ndarray
    n_unit: np.ndarray
    n_unit_raw: np.ndarray
    d_bar: np.ndarray
    bounds: DesignBounds | None
    direction: str = "maximize"
    seed: int | None = None
    steps: int | None = None
    kind: str = "optimization"
    n_failed: int = 0
    seeds: tuple[int | None, ...] = ()
    run_dirs: tuple[str | None, ...] = ()
    trial_numbers: tuple[int, ...] = ()
    attrs: dict = field(default_factory=dict)
    objective_kind: str = "family"
    parameters: tuple[str, ...] = ("n_unit", "d_bar")
    parameter_bounds: dict = field(default_factory=dict)
    params: tuple[dict, ...] = ()
    failures: tuple[tuple[int, str | None], ...] = ()
    objective_names: tuple[str, ...] = ()
    directions: tuple[str, ...] = ()
    objective_values: np.ndarray | None = None
    feasible: np.ndarray | None = None
    quantities: tuple[dict, ...] = ()

    def __post_init__(self) -> None:
        check_choice(f"{self.name}.direction", self.direction, ("maximize", "minimize"))
        n = len(self.objective)
        for label in ("n_unit", "n_unit_raw", "d_bar"):
            if len(getattr(self, label)) != n:
                raise InputError(f"{self.name}.{label}", len(getattr(self, label)), f"must have {n} entries")

    @property
    def size(self) -> int:
        return int(len(self.objective))

    @property
    def has_design(self) -> bool:
        """True when the trials are designs (n_unit, d_bar) with known bounds."""
        return self.bounds is not None and self.size > 0

    @property
    def is_family_study(self) -> bool:
        """True for a scaffold family's study, whose objective is N_bio (particles)."""
        return self.objective_kind == "family" and is_family(self.family)

    @property
    def maximize(self) -> bool:
        return self.direction == "maximize"

    @property
    def several(self) -> bool:
        """True for a study of several objectives."""
        return len(self.objective_names) > 1

    def running_best(self) -> np.ndarray:
        """Shape (n,): the best objective among trials 1..i, in the study's direction."""
        if self.size == 0:
            return np.array([], dtype=float)
        return np.maximum.accumulate(self.objective) if self.maximize else np.minimum.accumulate(self.objective)

    def design_of(self, index: int) -> dict:
        """The parameters of completed trial ``index``."""
        if self.params:
            return dict(self.params[index])
        return {"n_unit": int(self.n_unit[index]), "d_bar": float(self.d_bar[index])}

    def best_index(self) -> int:
        """Index of the best completed trial (the first one on ties)."""
        if self.size == 0:
            raise InputError(f"{self.name}.trials", 0, "must hold at least one completed trial")
        values = self.objective if self.maximize else -self.objective
        return int(np.argmax(values))


def load_trace_csv(path: Path | str, family: str, *, name: str | None = None,
                   acquisition: str = "unknown") -> StudyTrace:
    """Read a trace CSV with columns objective (or n_bio), n_unit (or n_unit_raw), d_bar,
    one row per evaluation in order. A continuous n_unit is floored, as the seed code did."""
    path = Path(path)
    check_choice("family", family, family_names())
    if not path.is_file():
        raise InputError("trace", str(path), "must be an existing CSV file")
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            header = [h.strip() for h in (reader.fieldnames or [])]
            columns = {}
            for key, aliases in TRACE_COLUMNS.items():
                found = [a for a in aliases if a in header]
                if not found:
                    raise InputError("trace columns", header, f"must include one of {', '.join(aliases)}")
                columns[key] = found[0]
            rows = [{(k or "").strip(): v for k, v in row.items()} for row in reader]
    except (UnicodeDecodeError, csv.Error) as error:
        raise InputError("trace", str(path), f"must be a UTF-8 text CSV file ({error})") from None
    try:
        data = {key: np.array([float(row[col]) for row in rows]) for key, col in columns.items()}
    except (TypeError, ValueError) as error:
        raise InputError("trace", str(path), f"must hold numbers only ({error})") from None
    bounds = family_bounds(family)
    n_raw = data["n_unit"]
    # The seed code drew n on [1, 16) and floored it; its upper end maps onto 15.
    n_unit = np.clip(np.floor(n_raw), bounds.n_min, bounds.n_max)
    return StudyTrace(
        name=name or path.stem,
        family=family,
        acquisition=acquisition,
        objective=data["objective"],
        n_unit=n_unit,
        n_unit_raw=n_raw,
        d_bar=data["d_bar"],
        bounds=bounds,
        seeds=(None,) * len(rows),
        run_dirs=(None,) * len(rows),
        trial_numbers=tuple(range(len(rows))),
        kind="imported",
        parameter_bounds=_family_parameter_bounds(bounds),
    )


def _family_parameter_bounds(bounds: DesignBounds) -> dict:
    return {"n_unit": (bounds.n_min, bounds.n_max, True), "d_bar": (bounds.d_min, bounds.d_max, False)}


def _parameter_bounds(study) -> dict:
    """name -> (low, high, integer) from the first trial that carries each distribution."""
    from optuna.distributions import IntDistribution

    found = {}
    for trial in study.get_trials(deepcopy=False):
        for name, dist in trial.distributions.items():
            if name not in found and hasattr(dist, "low"):
                found[name] = (float(dist.low), float(dist.high), isinstance(dist, IntDistribution))
    return found


def _bounds_from_distributions(study, family: str) -> DesignBounds | None:
    if is_family(family):
        return family_bounds(family)
    for trial in study.get_trials(deepcopy=False):
        dists = trial.distributions
        if "n_unit" in dists and "d_bar" in dists:
            return DesignBounds(float(dists["n_unit"].low), float(dists["n_unit"].high),
                                float(dists["d_bar"].low), float(dists["d_bar"].high))
    return None


def load_study(storage: str, study_name: str) -> StudyTrace:
    """Read one study from an Optuna storage URL; FAIL trials are counted, not included."""
    import optuna

    try:
        study = optuna.load_study(study_name=study_name, storage=storage)
    except KeyError:
        raise InputError("study_name", study_name, f"must name a study in {storage}") from None
    attrs = dict(study.user_attrs)
    family = str(attrs.get("family") or "unknown")
    objective_kind = str(attrs.get("objective_kind") or ("family" if is_family(family) else "custom"))
    parameter_bounds = _parameter_bounds(study)
    named = [p for p in str(attrs.get("parameters") or "").split(",") if p]
    parameters = tuple(named or parameter_bounds)
    bounds = _bounds_from_distributions(study, family)
    directions = tuple("minimize" if d == optuna.study.StudyDirection.MINIMIZE else "maximize"
                       for d in study.directions)
    direction = attrs.get("direction") or directions[0]
    several = len(directions) > 1
    names = tuple(part.split(":")[0] for part in str(attrs.get("objectives") or "").split(",") if part)
    if several and len(names) != len(directions):
        names = tuple(f"objective_{i}" for i in range(len(directions)))
    complete, failures = [], []
    for trial in study.get_trials(deepcopy=False):
        if trial.state == optuna.trial.TrialState.COMPLETE and trial.values is not None:
            complete.append(trial)
        elif trial.state == optuna.trial.TrialState.FAIL:
            error = trial.user_attrs.get("error")
            failures.append((trial.number, None if error is None else str(error)))
    n_failed = len(failures)
    complete.sort(key=lambda t: t.number)
    has_design = bounds is not None and all("n_unit" in t.params and "d_bar" in t.params for t in complete)
    nan = np.full(len(complete), np.nan)
    n_unit = np.array([float(t.params["n_unit"]) for t in complete]) if has_design else nan
    d_bar = np.array([float(t.params["d_bar"]) for t in complete]) if has_design else nan
    values = np.array([[float(v) for v in t.values] for t in complete]).reshape(len(complete), len(directions))
    return StudyTrace(
        name=study_name,
        family=family,
        acquisition=str(attrs.get("acquisition", "unknown")),
        objective=values[:, 0],
        n_unit=np.floor(n_unit),
        n_unit_raw=n_unit,
        d_bar=d_bar,
        bounds=bounds if has_design else None,
        direction=str(direction),
        seed=attrs.get("seed"),
        steps=attrs.get("steps"),
        kind=str(attrs.get("kind", "optimization")),
        n_failed=n_failed,
        seeds=tuple(t.user_attrs.get("seed") for t in complete),
        run_dirs=tuple(t.user_attrs.get("run_dir") for t in complete),
        trial_numbers=tuple(t.number for t in complete),
        attrs=attrs,
        objective_kind=objective_kind,
        parameters=parameters,
        parameter_bounds=parameter_bounds,
        params=tuple(dict(t.params) for t in complete),
        failures=tuple(failures),
        objective_names=names if several else (),
        directions=directions if several else (),
        objective_values=values if several else None,
        feasible=np.array([all(v <= 0 for v in t.constraints.values()) for t in complete]) if several else None,
        quantities=tuple({k: v for k, v in t.user_attrs.items()
                          if isinstance(v, int | float) and not isinstance(v, bool)} for t in complete),
    )


def list_studies(storage: str) -> list[tuple[str, dict]]:
    """Names and user attributes of every study in a storage."""
    import optuna

    return [(s.study_name, dict(s.user_attrs)) for s in optuna.get_all_study_summaries(storage)]


def find_characterization_studies(storage: str, family: str) -> list[StudyTrace]:
    """The characterization studies of ``family`` stored in ``storage``."""
    return [
        load_study(storage, name)
        for name, attrs in list_studies(storage)
        if attrs.get("kind") == "characterization" and attrs.get("family") == family
    ]


def find_optimization_studies(storage: str) -> list[str]:
    """Names of the studies in ``storage`` that are not characterization sweeps."""
    return [name for name, attrs in list_studies(storage) if attrs.get("kind") != "characterization"]
