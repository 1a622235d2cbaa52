"""Numbers a study is judged by (Zhai & Yeo 2023, sections 3.2-3.4): spread and mean of the
sampled objectives, the best trial, and how many late samples fall in a target region."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from porofilm.analysis.design_space import DesignBounds, TargetRegion
from porofilm.analysis.trace import StudyTrace
from porofilm.validation import check_int_range


@dataclass(frozen=True)
class TargetEfficiency:
    """Of the last ``window`` samples, ``observed`` lie in the target region; a uniform grid
    would put ``expected`` there (area share x window); improvement = observed/expected - 1,
    in percent."""

    window: int
    observed: int
    area_share: float
    expected: float
    improvement_percent: float

    def as_dict(self) -> dict:
        return {
            "window": self.window,
            "observed": self.observed,
            "area_share": self.area_share,
            "expected_uniform": self.expected,
            "improvement_percent": self.improvement_percent,
        }


def target_efficiency(n_unit: np.ndarray, d_bar: np.ndarray, target: TargetRegion,
                      bounds: DesignBounds, window: int = 100) -> TargetEfficiency:
    """Count the last ``window`` samples (shape (n,) arrays, in evaluation order) inside
    ``target`` against the uniform expectation (rule in porofilm.analysis.design_space)."""
    check_int_range("window", window, 1, 10**9)
    used = min(window, len(n_unit))
    observed = int(np.count_nonzero(target.contains(n_unit[-used:], d_bar[-used:]))) if used else 0
    share = target.area_share(bounds)
    expected = share * used
    improvement = (observed / expected - 1.0) * 100.0 if expected > 0 else float("nan")
    return TargetEfficiency(used, observed, share, expected, improvement)


def relative_difference_percent(value: float, reference: float) -> float:
    """How much ``value`` exceeds ``reference``, in percent of ``reference``."""
    return (value - reference) / reference * 100.0 if reference != 0 else float("nan")


def sample_statistics(trace: StudyTrace) -> dict:
    """Mean and variance (sample variance, ddof = 1, as MATLAB's ``var``) of the sampled
    objectives, their count, failed trials and the best trial."""
    values = trace.objective
    out = {
        "name": trace.name,
        "family": trace.family,
        "acquisition": trace.acquisition,
        "kind": trace.kind,
        "seed": trace.seed,
        "steps": trace.steps,
        "direction": trace.direction,
        "n_complete": trace.size,
        "n_failed": trace.n_failed,
        "mean": float(np.mean(values)) if trace.size else None,
        "variance": float(np.var(values, ddof=1)) if trace.size > 1 else None,
        "std": float(np.std(values, ddof=1)) if trace.size > 1 else None,
        "min": float(np.min(values)) if trace.size else None,
        "max": float(np.max(values)) if trace.size else None,
    }
    if trace.size:
        best = trace.best_index()
        out["best_trial"] = {
            "index": best,
            "trial_number": trace.trial_numbers[best] if trace.trial_numbers else best,
            "objective": float(values[best]),
            "n_unit": _number(trace.n_unit[best]),
            "d_bar": float(trace.d_bar[best]) if np.isfinite(trace.d_bar[best]) else None,
            "seed": trace.seeds[best] if trace.seeds else None,
        }
    return out


def compare_studies(a: dict, b: dict) -> dict:
    """Relative differences of ``b`` against ``a`` (sample statistics dicts), in percent, as
    the paper reports them (e.g. "UCB's variance is 32.08 % higher than EI's")."""
    return {
        "study": b["name"],
        "reference": a["name"],
        "variance_higher_percent": relative_difference_percent(b["variance"], a["variance"]),
        "mean_higher_percent": relative_difference_percent(b["mean"], a["mean"]),
        "best_higher_percent": relative_difference_percent(b["max"], a["max"]),
    }


def sampling_batches(count: int) -> list[tuple[int, int]]:
    """Index ranges [start, stop) of the batches in which sampled points are drawn: the
    paper's first 300 / next 100 / last 100 for 500 trials, thirds otherwise."""
    check_int_range("count", count, 0, 10**9)
    if count == 500:
        return [(0, 300), (300, 400), (400, 500)]
    edges = [round(count * k / 3) for k in range(4)]
    return [(edges[k], edges[k + 1]) for k in range(3)]


def replicate_summary(values: list[float], seeds: list) -> dict:
    """Mean, sample standard deviation and seeds of replicate runs of one design."""
    arr = np.asarray(values, dtype=float)
    return {
        "mean": float(arr.mean()),
        "std": float(arr.std(ddof=1)) if arr.size > 1 else None,
        "n": int(arr.size),
        "seeds": list(seeds),
        "values": [float(v) for v in arr],
    }


def _number(value: float):
    if value is None or not np.isfinite(value):
        return None
    return int(value) if float(value).is_integer() else float(value)
