"""Turn studies, sweeps and stored runs into the report: figures, stats.json, index.html."""

from __future__ import annotations

import json
import math
import re
import shutil
from collections import defaultdict
from pathlib import Path

import numpy as np

from porofilm import __version__
from porofilm.analysis import drawing
from porofilm.analysis.describe import scenario_facts, shared_facts, study_labels, study_scenario
from porofilm.analysis.design_space import TargetChoice, TargetRegion, target_on_box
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
from porofilm.analysis.front import DesignSlice, front_data, single_objective_optimum
from porofilm.analysis.findings import findings_block, findings_sentences, format_number, run_block, run_sentences
from porofilm.analysis.html import write_index
from porofilm.analysis.growth_comparison import comparable, first_design_runs, growth_against_reference
from porofilm.analysis.run_results import RunOutput
from porofilm.analysis.statistics import compare_studies, sample_statistics, target_efficiency
from porofilm.analysis.surface import FittedSurface, best_sampled_mean, fit_surface
from porofilm.analysis.trace import StudyTrace
from porofilm.errors import InputError
from porofilm.fronts import given_reference_point


def slug(text: str) -> str:
    """A file-name-safe version of a study name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "study"


def _target_for(trace: StudyTrace, override: TargetRegion | None, facts: dict | None) -> TargetChoice | None:
    """The target region of a study: ``--target`` as given, else the family's default carried
    onto the study's box (design_space.target_on_box); None for a study that is not a
    scaffold family's."""
    if override is not None:
        return TargetChoice(override, "the target region given with --target")
    if not trace.is_family_study:
        return None
    box = (facts or {}).get("box_um")
    box_m = tuple(v * 1e-6 for v in box) if isinstance(box, list) else None
    if facts is not None and box_m is None:
        return TargetChoice(None, "the study's runs differ in their box, so no target region applies")
    return target_on_box(trace.family, box_m, trace.bounds)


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
                 seed: int = 0,
                 comparison: tuple[list[RunOutput], list[RunOutput]] | None = None,
                 geometry=None) -> dict:
    """Write every figure (PNG and PDF), stats.json and a self-contained index.html into
    ``out_dir``; returns the statistics written to stats.json. ``comparison``: (a design's
    runs, unconfined runs) to compare as the paper's Figure 8 does
    (:func:`porofilm.analysis.growth_comparison.growth_against_reference`), as
    stats["growth_comparison"]; by default the runs of the first scaffold design among
    ``runs`` against ``reference_runs``. A study of several objectives gets its front, its
    hypervolume against evaluations and the designs that dominate the best design of the
    family's single-objective studies among ``traces`` (stats["fronts"]); ``geometry``
    (:mod:`porofilm.analysis.front`) draws the front's designs and gives the quantities that
    optimum's study did not record."""
    if not traces and not runs and not reference_runs:
        raise InputError("report inputs", 0, "must give at least one study, trace or run")
    for t in traces:
        if t.size == 0:
            raise InputError(f"study {t.name}", 0, "must hold at least one completed trial")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[dict] = []
    stats: dict = {"studies": {}, "comparisons": [], "characterization": [], "runs": [], "fronts": {}}
    surfaces: dict[str, FittedSurface] = {}
    facts = {t.name: study_scenario(t) for t in traces}
    labels = {t.name: study_labels(t, facts[t.name][0]) for t in traces}
    reference_facts = shared_facts([scenario_facts(r.scenario) for r in reference_runs if r.scenario]
                                   + [f for t in reference_traces for f in [study_scenario(t)[0]] if f])

    def add(figure, stem: str, title: str, caption: str, section: str) -> None:
        figures.append({"id": stem, "title": title, "caption": caption, "section": section,
                        **drawing.save_figure(figure, out, stem)})

    for trace in traces:
        lab = labels[trace.name]
        shared = facts[trace.name][0]
        entry = sample_statistics(trace)
        if entry["steps"] is None and shared is not None and isinstance(shared.get("steps"), int):
            entry["steps"] = shared["steps"]
        entry["objective_kind"] = trace.objective_kind
        choice = _target_for(trace, target, shared) if trace.has_design else None
        region = choice.region if choice is not None else None
        if trace.has_design:
            if trace.size >= 3:
                surface = fit_surface(trace.n_unit, trace.d_bar, trace.objective, trace.bounds, seed=seed)
                if trace.is_family_study:
                    surfaces.setdefault(trace.family, surface)
                value, index = best_sampled_mean(surface, trace.n_unit, trace.d_bar, trace.maximize)
                grid_best = surface.on_grid().best(trace.maximize)
                entry["best_posterior_mean"] = {"value": value, "n_unit": int(trace.n_unit[index]),
                                                "d_bar": float(trace.d_bar[index]),
                                                "over": "sampled designs"}
                entry["max_posterior_mean_grid"] = {"value": grid_best[0], "n_unit": int(grid_best[1]),
                                                    "d_bar": grid_best[2], "over": "integer n_unit x 141 d_bar"}
                space = design_space_data(trace, surface, region)
                entry["mean_objective_normalizer"] = space.normalizer
                scale = (f"divided by the mean sampled {lab.objective} ({format_number(space.normalizer)})"
                         if space.normalizer != 1.0 else f"in {lab.objective}")
                box_text = ("dashed box: the target region; " if region is not None else "")
                add(drawing.draw_design_space(space, lab), f"fig1_design_space_{slug(trace.name)}",
                    f"Design space reconstructed by the GP: {trace.name}",
                    f"Posterior mean of the GP (Matern 5/2) over integer {lab.short('n_unit')} and "
                    f"{lab.short('d_bar')}, {scale}; markers: the sampled designs in evaluation batches "
                    f"({', '.join(b[0] for b in space.batches)}); {box_text}right panel: "
                    f"{space.zoom[2].removeprefix('(b) ')}.", "design")
                entry["design_space_zoom"] = space.zoom[2].removeprefix("(b) ")
            else:
                entry["design_space_note"] = (f"{trace.size} completed trials: the GP map needs at least 3, "
                                              "so figure 1 is left out")
            density = sampling_density(trace)
            add(drawing.draw_sampling_density(density, lab), f"fig2_sampling_density_{slug(trace.name)}",
                f"Sampling density: {trace.name}",
                f"Share of all {trace.size} samples in each cell of a {density.percent.shape[0]} x "
                f"{density.percent.shape[1]} grid over the design space (%).", "design")
            add(drawing.draw_design_strip(trace.name, normalized_design_strip(trace), lab),
                f"fig3c_design_strip_{slug(trace.name)}",
                f"Design variables against iteration: {trace.name}",
                f"{lab.short('n_unit')} and {lab.short('d_bar')} scaled to [0, 1] by the study's bounds, "
                "one column per iteration.", "history")
        if choice is not None:
            if region is not None:
                efficiency = target_efficiency(trace.n_unit, trace.d_bar, region, trace.bounds)
                entry["target_region"] = {**region.as_dict(), **efficiency.as_dict(), "basis": choice.basis}
                if efficiency.expected < 1.0:
                    entry["target_region"]["improvement_percent"] = None
                    entry["target_region"]["note"] = (
                        f"a uniform grid would place {format_number(efficiency.expected)} of the "
                        f"{efficiency.window} samples there, fewer than one, so the ratio is left out")
            else:
                entry["target_region_note"] = choice.basis
        stats["studies"][trace.name] = entry

    if traces:
        history_labels = [labels[t.name] for t in traces]
        add(drawing.draw_histories(objective_histories(traces), objectives_by_acquisition(traces),
                                   history_labels),
            "fig3_objective_history", "Objective against iteration and per acquisition",
            "Left: " + "; ".join(f"{t.name}: {labels[t.name].objective_text}, best so far = running "
                                 f"{'maximum' if t.maximize else 'minimum'} (dashed)" for t in traces)
            + ", in evaluation order. Right: box plots of the sampled objectives per acquisition "
            "function (box: quartiles, whiskers 1.5 IQR).", "history")

    for trace in (t for t in traces if t.several):
        stats["fronts"][trace.name] = _front(trace, traces, geometry, add)

    by_family: dict[str, list[str]] = defaultdict(list)
    for trace in traces:
        by_family[trace.family].append(trace.name)
    for family, names in by_family.items():
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                stats["comparisons"].append({"family": family, **compare_studies(
                    stats["studies"][a], stats["studies"][b])})

    rows = [{"study": name, **entry["target_region"]} for name, entry in stats["studies"].items()
            if "target_region" in entry and entry["target_region"]["improvement_percent"] is not None]
    if rows:
        add(drawing.draw_target_efficiency(rows), "fig4_target_efficiency",
            "Target-region efficiency",
            "Of the last " + ", ".join(f"{r['window']} samples of {r['study']}" for r in rows)
            + ": how many lie in the study's target region, against the count a uniform grid would "
            "place there (area share x samples); labels: observed / expected and the change in %.",
            "design")

    for sweep in characterizations:
        data = characterization_data(sweep, surfaces.get(sweep.family))
        stats["characterization"].append({
            "study": sweep.name, "family": sweep.family, "sweep": data.sweep, "fixed": data.fixed,
            "values": data.values, "mean": data.mean, "std": data.std,
            "n_runs": sweep.size, "n_failed": sweep.n_failed})
        add(drawing.draw_characterization(data, study_labels(sweep, study_scenario(sweep)[0])),
            f"fig5_characterization_{slug(sweep.name)}",
            f"Characterization: {sweep.name}",
            f"Simulated objective along {data.sweep} at fixed "
            + ", ".join(f"{k} = {v:g}" for k, v in data.fixed.items())
            + " (mean and sample standard deviation over replicates; dots: single runs)"
            + (" over the GP posterior mean of the family's study." if data.gp_values is not None else "."),
            "characterization")

    table = best_designs_table(list(traces) + list(characterizations), list(reference_runs),
                               list(reference_traces))
    stats["best_designs"] = table
    if table["rows"]:
        family_labels = next((labels[t.name] for t in traces if t.is_family_study), None)
        counts = ", ".join(f"{r['family']} n = {r['replicates_n']}" for r in table["rows"])
        if table["unconfined"] is not None:
            counts += f", unconfined n = {table['unconfined']['n']}"
        add(drawing.draw_best_designs(table, family_labels), "fig6_best_designs", "Best design of each family",
            "Objective of the best sampled design of each family against unconfined growth (hatched): "
            f"mean over its runs ({counts}); error bars: sample standard deviation, drawn where n > 1.",
            "best")

    shown_runs = list(runs)
    histories = particle_histories(shown_runs)
    if histories:
        steps_dt = {(r.scenario or {}).get("integration", {}).get("dt_s") for r in shown_runs if r.timeseries is not None}
        add(drawing.draw_particle_histories(histories, steps_dt.pop() if len(steps_dt) == 1 else None),
            "fig7a_particles_against_step",
            "Total particles against step", "HET plus EPS particles in the whole box.", "runs")
    profiles = z_profiles(shown_runs, zprofile_step)
    if profiles:
        chosen = sorted({p[1] for p in profiles})
        steps_text = ", ".join(str(s) for s in chosen)
        add(drawing.draw_z_profiles(profiles), "fig7b_z_profile",
            "Particles in z slices",
            f"Particle counts in each of the z slices at step {steps_text} (the recorded step "
            f"nearest to {zprofile_step}).", "runs")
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
    if comparison is None:
        comparison = (first_design_runs(shown_runs), list(reference_runs))
    design_runs, unconfined_runs = comparable(comparison[0]), comparable(comparison[1])
    if design_runs and unconfined_runs:
        stats["growth_comparison"] = growth_against_reference(design_runs, unconfined_runs, zprofile_step)
    stats["run"] = run_block(traces, labels, facts, list(reference_runs), list(reference_traces),
                             __version__, reference_facts)
    stats["findings"] = findings_block(traces, list(reference_runs), list(reference_traces), facts,
                                       reference_facts, stats["comparisons"])
    stats["figures"] = [{k: f[k] for k in ("id", "title", "png", "pdf")} for f in figures]
    stats["run_images"] = run_images
    stats = _clean(stats)
    stats["run"]["text"] = run_sentences(stats["run"])
    stats["findings"]["text"] = findings_sentences(stats["findings"], stats["run"])
    (out / "stats.json").write_text(json.dumps(stats, indent=2))
    write_index(out, stats, figures, run_images)
    return stats


def _front(trace: StudyTrace, traces: list[StudyTrace], geometry, add) -> dict:
    """Figures and stats of one study of several objectives (build_report)."""
    singles = [t for t in traces if not t.several and t.is_family_study and t.family == trace.family and t.size]
    optimum = None
    if singles and trace.objective_names[0] == "n_bio":
        best = max(singles, key=lambda t: t.objective[t.best_index()])
        optimum = single_objective_optimum(best, trace.objective_names, geometry)
    data = front_data(trace, optimum)
    slices = ({int(i): DesignSlice(*geometry.slice(trace.family, trace.design_of(int(i)))) for i in data.front}
              if geometry else {})
    names = " and ".join(f"{n} ({'maximized' if d == 'maximize' else 'minimized'})"
                         for n, d in zip(data.names, data.directions, strict=True))
    beside = (f"; beside it, each numbered design cut at {next(iter(slices.values())).plane} (grey: scaffold)"
              if slices else "")
    star = (f"; star: the best design of {optimum.study}, ringed: the trials that dominate it"
            if optimum is not None else "")
    add(drawing.draw_front(data, slices), f"fig9_front_{slug(trace.name)}", f"Pareto front: {trace.name}",
        f"{names} of all {trace.size} trials; line: the feasible non-dominated ones, numbered by "
        f"{data.names[0]}{star}{beside}.", "front")
    add(drawing.draw_hypervolume(data), f"fig10_hypervolume_{slug(trace.name)}",
        f"Hypervolume against evaluations: {trace.name}",
        "Hypervolume of the feasible trials so far over the reference point ("
        + ", ".join(f"{n} = {format_number(v)}" for n, v in zip(data.names, data.reference_point, strict=True))
        + (", the study's" if given_reference_point(trace.attrs.get("reference_point"), len(data.names)) is not None else
           ", the sampler's: 10 % of the feasible front's range beyond its nadir") + ").", "front")

    def row(i: int) -> dict:
        return {"trial": int(data.trial_numbers[i]), "design": trace.design_of(i),
                **{n: float(v) for n, v in zip(data.names, data.values[i], strict=True)}}

    return {
        "objectives": list(data.names), "directions": list(data.directions),
        "reference_point": data.reference_point.tolist(), "hypervolume": data.hypervolume.tolist(),
        "front": [row(int(i)) for i in data.front],
        "optimum": None if optimum is None else {
            "study": optimum.study, "trial": optimum.trial, "design": optimum.design,
            **{n: float(v) for n, v in zip(data.names, optimum.values, strict=True)}},
        "dominating_optimum": [row(int(i)) for i in data.dominating],
    }


def histories_final(run: RunOutput) -> int | None:
    """Total particles (HET + EPS) at the last time-series row, or None without one."""
    if run.timeseries is None or run.timeseries["step"].size == 0:
        return None
    return int(round(run.timeseries["n_het"][-1] + run.timeseries["n_eps"][-1]))
