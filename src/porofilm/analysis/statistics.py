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
    the paper reports them (e.g. "UCB's variance is 32.08 % higher than EI's"); "best" is
    each study's best trial in its direction. None where a study has too few trials."""
    def diff(key_b, key_a):
        return None if key_b is None or key_a is None else relative_difference_percent(key_b, key_a)

    return {
        "study": b["name"],
        "reference": a["name"],
        "variance_higher_percent": diff(b["variance"], a["variance"]),
        "mean_higher_percent": diff(b["mean"], a["mean"]),
        "best_higher_percent": diff(b.get("best_trial", {}).get("objective"),
                                    a.get("best_trial", {}).get("objective")),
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


def design_runs(traces: list[StudyTrace], n_unit: float, d_bar: float) -> tuple[list[float], list]:
    """(objectives, seeds) of every run of the design (n_unit, d_bar) in ``traces``; a run
    that two studies share (same design and seed) counts once."""
    values, seeds = [], []
    for t in traces:
        same = (t.n_unit == n_unit) & np.isclose(t.d_bar, d_bar, rtol=0, atol=1e-9)
        for k in np.flatnonzero(same):
            seed = t.seeds[k] if t.seeds else None
            if seed is not None and seed in seeds:
                continue
            values.append(float(t.objective[k]))
            seeds.append(seed)
    return values, seeds


def difference_interval(values: list[float], reference: list[float], level: float = 0.95) -> dict:
    """Difference of means ``mean(values) - mean(reference)`` with Welch's ``level``
    confidence interval (unequal variances, Welch-Satterthwaite degrees of freedom).
    The interval is None, with ``note`` saying why, unless both sides have two runs or more;
    with no spread on either side it is the difference itself."""
    from scipy.stats import t as student_t

    a = np.asarray(values, dtype=float)
    b = np.asarray(reference, dtype=float)
    out = {"difference": float(a.mean() - b.mean()), "level": level, "ci": None, "dof": None, "note": None}
    if a.size < 2 or b.size < 2:
        out["note"] = (f"no confidence interval: {_runs(a.size)} of the design and {_runs(b.size)} of the "
                       "reference, and an interval needs at least two of each")
        return out
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    if va + vb == 0:
        out["ci"] = [out["difference"], out["difference"]]
        out["note"] = "every run on each side gave the same value"
        return out
    dof = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    half = float(student_t.ppf(0.5 + level / 2, dof)) * float(np.sqrt(va + vb))
    out["ci"] = [out["difference"] - half, out["difference"] + half]
    out["dof"] = float(dof)
    return out


def _runs(n: int) -> str:
    return "1 run" if n == 1 else f"{n} runs"


def _number(value: float):
    if value is None or not np.isfinite(value):
        return None
    return int(value) if float(value).is_integer() else float(value)
