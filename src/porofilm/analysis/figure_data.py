"""The numbers behind each figure of the report, computed apart from any drawing.

Every function returns plain arrays and dicts (documented shapes); the functions in
``porofilm.analysis.drawing`` only draw them. Figure numbers follow the report:
1 design space, 2 sampling density, 3 histories, 4 target efficiency, 5 characterization,
6 best designs against unconfined growth, 7 stored simulation outputs.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from porofilm.analysis.design_space import DesignBounds, TargetRegion
from porofilm.analysis.run_results import RunOutput, particles_against_step, z_slice_counts
from porofilm.analysis.statistics import (
    design_runs,
    difference_interval,
    replicate_summary,
    sampling_batches,
)
from porofilm.analysis.surface import DesignSurface, FittedSurface
from porofilm.analysis.trace import StudyTrace
from porofilm.validation import check_int_range


@dataclass(frozen=True)
class DesignSpaceData:
    """Figure 1. normalized_mean: shape (n_n, n_d), posterior mean / normalizer on
    surface.n_values x surface.d_values (normalizer: the mean sampled objective of a family
    study, as the paper's map; 1 otherwise); batches: (label, n_unit (m,), d_bar (m,));
    zoom: the window of panel (b), ((n_lo, n_hi), (d_lo, d_hi), title); maximize: the
    study's direction."""

    study: str
    surface: DesignSurface
    mean_objective: float
    best_objective: float
    normalized_mean: np.ndarray
    batches: tuple[tuple[str, np.ndarray, np.ndarray], ...]
    target: TargetRegion | None
    bounds: DesignBounds
    zoom: tuple
    normalizer: float = 1.0
    maximize: bool = True


def zoom_window(trace: StudyTrace, target: TargetRegion | None,
                last: tuple[np.ndarray, np.ndarray]) -> tuple:
    """Panel (b) of figure 1: the target region (padded by a tenth of its D range) when a
    sampled design lies in it, else the designs of the last batch (padded by one N_unit and a
    tenth of the D range), within the bounds. Returns ((n_lo, n_hi), (d_lo, d_hi), title);
    (None, None, reason) when the last batch holds fewer than two designs."""
    b = trace.bounds
    if target is not None and np.any(target.contains(trace.n_unit, trace.d_bar)):
        d_lo, d_hi = max(target.d_lo, b.d_min), min(target.d_hi, b.d_max)
        pad = 0.1 * (d_hi - d_lo)
        n_range = (max(target.n_lo, b.n_min) - 0.5, min(target.n_hi, b.n_max) + 0.5)
        d_range = (max(d_lo - pad, b.d_min), min(d_hi + pad, b.d_max))
        return n_range, d_range, "(b) target design region"
    n, d = last
    if n.size < 2:
        where = "; none in the target region" if target is not None else ""
        return None, None, f"not enough trials for a zoom ({_count(trace.size, 'trial')}{where})"
    pad = 0.1 * b.d_span
    n_range = (max(float(n.min()) - 1, b.n_min) - 0.5, min(float(n.max()) + 1, b.n_max) + 0.5)
    d_range = (max(float(d.min()) - pad, b.d_min), min(float(d.max()) + pad, b.d_max))
    title = f"(b) around the last {_count(n.size, 'trial')}"
    if target is not None:
        title += " (none in the target region)"
    return n_range, d_range, title


def _count(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def design_space_data(trace: StudyTrace, surface: FittedSurface, target: TargetRegion | None,
                      d_points: int = 141) -> DesignSpaceData:
    """Posterior mean (normalized by the mean sampled objective for a family study with a
    positive mean) and the sampled designs split into batches (statistics.sampling_batches)."""
    grid = surface.on_grid(d_points)
    mean_objective = float(np.mean(trace.objective))
    normalizer = mean_objective if trace.is_family_study and mean_objective > 0 else 1.0
    batches = []
    for start, stop in sampling_batches(trace.size):
        if stop > start:
            label = f"trial {stop}" if stop == start + 1 else f"trials {start + 1}-{stop}"
            batches.append((label, trace.n_unit[start:stop], trace.d_bar[start:stop]))
    best_objective = float(trace.objective[trace.best_index()])
    zoom = zoom_window(trace, target, batches[-1][1:])
    return DesignSpaceData(trace.name, grid, mean_objective, best_objective, grid.mean / normalizer,
                           tuple(batches), target, trace.bounds, zoom, normalizer, trace.maximize)


@dataclass(frozen=True)
class DensityData:
    """Figure 2. percent: shape (bins, bins) indexed [n bin, d bar bin], sums to 100;
    n_edges over [N_min, N_max + 1) (the continuous domain floored to n_unit), d_edges over
    [D_min, D_max]; continuous: n positions are values before flooring (imported traces)."""

    study: str
    n_edges: np.ndarray
    d_edges: np.ndarray
    percent: np.ndarray
    continuous: bool = False


def sampling_density(trace: StudyTrace, bins: int = 20) -> DensityData:
    """A bins x bins histogram of the sampled designs in percent of all samples. A design's
    n position is its continuous value before flooring when known (imported traces), else
    the centre n + 0.5 of the interval [n, n + 1) that floors to it."""
    check_int_range("bins", bins, 1, 1000)
    b = trace.bounds
    n_edges = np.linspace(b.n_min, b.n_max + 1.0, bins + 1)
    d_edges = np.linspace(b.d_min, b.d_max, bins + 1)
    continuous = not np.array_equal(trace.n_unit_raw, trace.n_unit)
    n_position = trace.n_unit_raw if continuous else trace.n_unit + 0.5
    n_position = np.clip(n_position, b.n_min, np.nextafter(b.n_max + 1.0, -np.inf))
    counts, _, _ = np.histogram2d(n_position, np.clip(trace.d_bar, b.d_min, b.d_max),
                                  bins=[n_edges, d_edges])
    return DensityData(trace.name, n_edges, d_edges, 100.0 * counts / max(trace.size, 1), continuous)


def objective_histories(traces: list[StudyTrace]) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """Figure 3a. (study, iteration 1..n (n,), objective (n,), best so far in the study's
    direction (n,)) per study."""
    return [(t.name, np.arange(1, t.size + 1), t.objective, t.running_best()) for t in traces]


def objectives_by_acquisition(traces: list[StudyTrace]) -> dict[str, np.ndarray]:
    """Figure 3b. acquisition -> all sampled objectives of the studies using it, per family
    when several families are reported ("family / acquisition")."""
    families = {t.family for t in traces}
    groups: dict[str, list[np.ndarray]] = defaultdict(list)
    for t in traces:
        key = t.acquisition if len(families) == 1 else f"{t.family} / {t.acquisition}"
        groups[key].append(t.objective)
    return {k: np.concatenate(v) for k, v in groups.items()}


def normalized_design_strip(trace: StudyTrace) -> np.ndarray:
    """Figure 3c. shape (2, n): n_unit and d_bar scaled to [0, 1] by the design bounds,
    per iteration."""
    b = trace.bounds
    return np.vstack([(trace.n_unit - b.n_min) / b.n_span, (trace.d_bar - b.d_min) / b.d_span])


@dataclass(frozen=True)
class SweepData:
    """Figure 5. values: shape (k,) swept values; mean/std: shape (k,) over replicates;
    points: (value, objective) of every run; gp_values/gp_mean: the study's GP surface
    along the same line (None without a fitted surface)."""

    study: str
    sweep: str
    fixed: dict
    values: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    points: tuple[np.ndarray, np.ndarray]
    gp_values: np.ndarray | None
    gp_mean: np.ndarray | None


def characterization_data(sweep_trace: StudyTrace, surface: FittedSurface | None) -> SweepData:
    """Mean and spread of the simulated objective along the sweep and the GP along it."""
    sweep = str(sweep_trace.attrs.get("sweep"))
    fixed = dict(sweep_trace.attrs.get("fixed") or {})
    along = sweep_trace.n_unit if sweep == "n_unit" else sweep_trace.d_bar
    values = np.unique(along)
    groups = [sweep_trace.objective[along == v] for v in values]
    mean = np.array([g.mean() for g in groups])
    std = np.array([g.std(ddof=1) if g.size > 1 else 0.0 for g in groups])
    gp_values = gp_mean = None
    if surface is not None:
        b = surface.bounds
        if sweep == "n_unit":
            gp_values = np.arange(int(b.n_min), int(b.n_max) + 1, dtype=float)
            gp_mean, _ = surface.predict(gp_values, np.full_like(gp_values, fixed["d_bar"]))
        else:
            gp_values = np.linspace(b.d_min, b.d_max, 141)
            gp_mean, _ = surface.predict(np.full_like(gp_values, fixed["n_unit"]), gp_values)
    return SweepData(sweep_trace.name, sweep, fixed, values, mean, std,
                     (along, sweep_trace.objective), gp_values, gp_mean)


def best_designs_table(traces: list[StudyTrace], reference_runs: list[RunOutput],
                       reference_traces: list[StudyTrace] = ()) -> dict:
    """Figure 6 / Table 1. Per scaffold family the best design its optimization studies sampled
    (in the studies' direction; over its characterization sweeps only when it has no
    optimization study: the design whose replicates ``reproduce`` runs), with every run of that
    same design in any of its studies (replicates: seeds, mean,
    spread), against unconfined growth (reference runs' n_bio and unconfined studies'
    objectives). improvement_percent compares the best design's mean with the unconfined mean
    (None when that mean is 0); difference: the difference of means with its 95 % interval
    (statistics.difference_interval). Test-function studies have no row."""
    by_family: dict[str, list[StudyTrace]] = defaultdict(list)
    for t in traces:
        if t.has_design and t.is_family_study:
            by_family[t.family].append(t)
    unconfined_values = [float(r.summary["n_bio"]) for r in reference_runs if "n_bio" in r.summary]
    unconfined_seeds = [r.summary.get("seed") for r in reference_runs if "n_bio" in r.summary]
    for t in reference_traces:
        unconfined_values += [float(v) for v in t.objective]
        unconfined_seeds += list(t.seeds)
    unconfined = replicate_summary(unconfined_values, unconfined_seeds) if unconfined_values else None
    rows = []
    for family, studies in sorted(by_family.items()):
        best = None
        for t in [t for t in studies if t.kind != "characterization"] or studies:
            i = t.best_index()
            value = float(t.objective[i])
            if best is None or (value > best[0] if t.maximize else value < best[0]):
                best = (value, float(t.n_unit[i]), float(t.d_bar[i]))
        best_value, best_n, best_d = best
        values, seeds = design_runs(studies, best_n, best_d)
        row = {"family": family, "n_unit": int(best_n), "d_bar": best_d, "best": best_value,
               **{f"replicates_{k}": v for k, v in replicate_summary(values, seeds).items()}}
        if unconfined is not None:
            row["improvement_percent"] = (
                (row["replicates_mean"] / unconfined["mean"] - 1) * 100 if unconfined["mean"] != 0 else None)
            row["difference"] = difference_interval(values, unconfined_values)
        rows.append(row)
    return {"rows": rows, "unconfined": unconfined}


def particle_histories(runs: list[RunOutput]) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Figure 7a. (label, step (k,), total particles (k,)) per run with a time series."""
    out = []
    for run in runs:
        if run.timeseries is not None:
            step, total = particles_against_step(run)
            out.append((run.label, step, total))
    return out


def z_profiles(runs: list[RunOutput], step: int) -> list[tuple[str, int, np.ndarray, np.ndarray]]:
    """Figure 7b. (label, recorded step, slice centres in m (100,), counts (100,)) per run."""
    out = []
    for run in runs:
        if run.zprofile is not None:
            chosen, centres, counts = z_slice_counts(run, step)
            out.append((run.label, chosen, centres, counts))
    return out
