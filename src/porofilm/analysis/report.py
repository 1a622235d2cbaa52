"""Turn studies, sweeps and stored runs into the report: figures, stats.json, index.html."""

from __future__ import annotations

import json
import math
import re
import shutil
from collections import defaultdict
from pathlib import Path

import numpy as np

from porofilm.analysis import drawing
from porofilm.analysis.design_space import FAMILIES, TargetRegion, default_target
from porofilm.analysis.figure_data import (
    best_designs_table,
    characterization_data,
    design_space_data,
    normalized_design_strip,
    objective_histories,
    objectives_by_acquisition,
    particle_histories,
    sampling_density,
    z_profiles,
)
from porofilm.analysis.html import write_index
from porofilm.analysis.runs import RunOutput
from porofilm.analysis.statistics import compare_studies, sample_statistics, target_efficiency
from porofilm.analysis.surface import FittedSurface, best_sampled_mean, fit_surface
from porofilm.analysis.trace import StudyTrace
from porofilm.errors import InputError


def slug(text: str) -> str:
    """A file-name-safe version of a study name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "study"


def _target_for(family: str, override: TargetRegion | None) -> TargetRegion | None:
    if override is not None:
        return override
    return default_target(family) if family in FAMILIES else None


def _clean(value):
    """Make numbers JSON-safe: numpy scalars to Python, NaN and inf to None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def build_report(traces: list[StudyTrace], out_dir: Path | str, *,
                 target: TargetRegion | None = None,
                 characterizations: list[StudyTrace] = (),
                 reference_runs: list[RunOutput] = (),
                 reference_traces: list[StudyTrace] = (),
                 runs: list[RunOutput] = (),
                 zprofile_step: int = 12000,
                 seed: int = 0) -> dict:
    """Write every figure (PNG and PDF), stats.json and a self-contained index.html into
    ``out_dir``; returns the statistics written to stats.json."""
    if not traces and not runs and not reference_runs:
        raise InputError("report inputs", 0, "must give at least one study, trace or run")
    for t in traces:
        if t.size == 0:
            raise InputError(f"study {t.name}", 0, "must hold at least one completed trial")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[dict] = []
    stats: dict = {"studies": {}, "comparisons": [], "characterization": [], "runs": []}
    surfaces: dict[str, FittedSurface] = {}

    def add(figure, stem: str, title: str, caption: str, section: str) -> None:
        figures.append({"id": stem, "title": title, "caption": caption, "section": section,
                        **drawing.save_figure(figure, out, stem)})

    for trace in traces:
        entry = sample_statistics(trace)
        region = _target_for(trace.family, target) if trace.has_design else None
        if trace.has_design and trace.size >= 3:
            surface = fit_surface(trace.n_unit, trace.d_bar, trace.objective, trace.bounds, seed=seed)
            surfaces.setdefault(trace.family, surface)
            value, index = best_sampled_mean(surface, trace.n_unit, trace.d_bar)
            grid_best = surface.on_grid().best()
            entry["best_posterior_mean"] = {"value": value, "n_unit": int(trace.n_unit[index]),
                                            "d_bar": float(trace.d_bar[index]),
                                            "over": "sampled designs"}
            entry["max_posterior_mean_grid"] = {"value": grid_best[0], "n_unit": int(grid_best[1]),
                                                "d_bar": grid_best[2], "over": "integer n_unit x 141 d_bar"}
            if region is not None:
                space = design_space_data(trace, surface, region)
                entry["mean_objective_normalizer"] = space.mean_objective
                add(drawing.draw_design_space(space), f"fig1_design_space_{slug(trace.name)}",
                    f"Design space reconstructed by the GP: {trace.name}",
                    "Posterior mean of the GP (Matern 5/2) over integer N_unit and D, divided by the "
                    f"mean sampled objective ({space.mean_objective:.1f}); markers: the sampled "
                    "designs in evaluation batches; dashed box and right panel: the target region.",
                    "design")
        if trace.has_design:
            density = sampling_density(trace)
            add(drawing.draw_sampling_density(density), f"fig2_sampling_density_{slug(trace.name)}",
                f"Sampling density: {trace.name}",
                "Share of all samples in each cell of a 20 x 20 grid over the design space (%).",
                "design")
            add(drawing.draw_design_strip(trace.name, normalized_design_strip(trace)),
                f"fig3c_design_strip_{slug(trace.name)}",
                f"Design variables against iteration: {trace.name}",
                "N_unit and D scaled to [0, 1] by the family's bounds, one column per iteration.",
                "history")
        if region is not None:
            efficiency = target_efficiency(trace.n_unit, trace.d_bar, region, trace.bounds)
            entry["target_region"] = {**region.as_dict(), **efficiency.as_dict()}
        stats["studies"][trace.name] = entry

    if traces:
        add(drawing.draw_histories(objective_histories(traces), objectives_by_acquisition(traces)),
            "fig3_objective_history", "Objective against iteration and per acquisition",
            "Left: the sampled objective N_bio (particles in the objective region) of each study "
            "in evaluation order, dashed: the best so far. Right: box plots of "
            "the sampled objectives per acquisition function (box: quartiles, whiskers 1.5 IQR).",
            "history")

    by_family: dict[str, list[str]] = defaultdict(list)
    for trace in traces:
        by_family[trace.family].append(trace.name)
    for family, names in by_family.items():
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                stats["comparisons"].append({"family": family, **compare_studies(
                    stats["studies"][a], stats["studies"][b])})

    rows = [{"study": name, **entry["target_region"]} for name, entry in stats["studies"].items()
            if "target_region" in entry]
    if rows:
        add(drawing.draw_target_efficiency(rows), "fig4_target_efficiency",
            "Target-region efficiency",
            f"Of the last {rows[0]['window']} samples of each study, how many lie in its target "
            "region, against the count a uniform grid would place there (area share x samples); "
            "labels: the improvement over the uniform grid.", "design")

    for sweep in characterizations:
        data = characterization_data(sweep, surfaces.get(sweep.family))
        stats["characterization"].append({
            "study": sweep.name, "family": sweep.family, "sweep": data.sweep, "fixed": data.fixed,
            "values": data.values, "mean": data.mean, "std": data.std,
            "n_runs": sweep.size, "n_failed": sweep.n_failed})
        add(drawing.draw_characterization(data), f"fig5_characterization_{slug(sweep.name)}",
            f"Characterization: {sweep.name}",
            f"Simulated objective along {data.sweep} at fixed "
            + ", ".join(f"{k} = {v:g}" for k, v in data.fixed.items())
            + " (mean and sample standard deviation over replicates; dots: single runs) over the "
            "GP posterior mean of the family's study.", "characterization")

    table = best_designs_table(list(traces) + list(characterizations), list(reference_runs),
                               list(reference_traces))
    stats["best_designs"] = table
    if table["rows"]:
        add(drawing.draw_best_designs(table), "fig6_best_designs", "Best design of each family",
            "Objective of the best sampled design of each family (mean and sample standard "
            "deviation over its replicate runs) against unconfined growth (hatched).", "best")

    shown_runs = list(runs)
    histories = particle_histories(shown_runs)
    if histories:
        add(drawing.draw_particle_histories(histories), "fig7a_particles_against_step",
            "Total particles against step", "HET plus EPS particles in the whole box.", "runs")
    profiles = z_profiles(shown_runs, zprofile_step)
    if profiles:
        add(drawing.draw_z_profiles(profiles), "fig7b_z_profile",
            "Particles in z slices", f"Particle counts in each of the z slices at the recorded step "
            f"nearest to {zprofile_step}.", "runs")
    run_images = []
    for run in shown_runs:
        final = histories_final(run)
        stats["runs"].append({"label": run.label, "path": str(run.path), "summary": run.summary,
                              "final_particles": final,
                              "zprofile_step": next((p[1] for p in profiles if p[0] == run.label), None)})
        for kind, step, path in run.images:
            target_dir = out / "runs" / slug(run.path.name)
            target_dir.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, target_dir / path.name)
            run_images.append({"run": run.label, "kind": kind, "step": step,
                               "png": str((target_dir / path.name).relative_to(out))})
    stats["figures"] = [{k: f[k] for k in ("id", "title", "png", "pdf")} for f in figures]
    stats["run_images"] = run_images
    stats = _clean(stats)
    (out / "stats.json").write_text(json.dumps(stats, indent=2))
    write_index(out, stats, figures, run_images)
    return stats


def histories_final(run: RunOutput) -> float | None:
    if run.timeseries is None or run.timeseries["step"].size == 0:
        return None
    return float(run.timeseries["n_het"][-1] + run.timeseries["n_eps"][-1])
