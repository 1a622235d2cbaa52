"""The report's two opening blocks as data: what was run (``run_block``) and what it found
(``findings_block``), stored in stats.json under ``run`` and ``findings``; and the sentences
the page shows, written only from those dicts (``run_sentences``, ``findings_sentences``).

Objective values are in the study's unit (N_bio: particles); lengths in um; times in s.
"""

from __future__ import annotations

import math

import numpy as np

from porofilm.analysis.describe import StudyLabels, region_text
from porofilm.analysis.run_results import RunOutput
from porofilm.analysis.statistics import design_runs, difference_interval, replicate_summary
from porofilm.analysis.trace import StudyTrace

# Facts of a scenario that must agree for a study and the unconfined runs to be compared.
COMPARED_FACTS = ("box_um", "steps", "dt_s", "nutrient_mode", "objective_region_um", "inoculum")


def format_number(value, digits: int = 4) -> str:
    """Integers (and integer-valued floats) as integers without separators, other floats
    to ``digits`` significant digits (fixed point from 1e-3 to 1e6), None as "–"."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        value = float(value)
        if not math.isfinite(value):
            return "–"
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        if abs(value) >= 1e6 or abs(value) < 1e-3:
            return f"{value:.{digits - 1}e}"
        if abs(value) >= 10 ** digits:
            return f"{value:.1f}"
        return f"{value:.{digits}g}"
    return str(value)


def _count(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _signed(value) -> str:
    text = format_number(value)
    return text if text.startswith("-") or text == "–" else "+" + text


def _parameters(trace: StudyTrace, labels: StudyLabels) -> list[dict]:
    out = []
    for name in trace.parameters:
        low, high, integer = trace.parameter_bounds.get(name, (None, None, None))
        if integer:
            low, high = int(low), int(high)
        out.append({"name": name, "label": labels.short(name), "low": low, "high": high, "integer": integer})
    return out


def run_block(traces: list[StudyTrace], labels: dict[str, StudyLabels], facts: dict[str, tuple],
              reference_runs: list[RunOutput], reference_traces: list[StudyTrace], version: str,
              reference_facts: dict | None) -> dict:
    """What was run. ``facts``: study -> (shared scenario facts or None, runs read);
    ``reference_facts``: shared facts of the unconfined runs (None when unknown)."""
    studies = {}
    for t in traces:
        shared, read = facts.get(t.name, (None, 0))
        lab = labels[t.name]
        entry = {
            "description": lab.description,
            "objective_kind": t.objective_kind,
            "family": t.family,
            "acquisition": t.acquisition,
            "direction": t.direction,
            "objective": {"name": lab.objective, "unit": lab.unit, "text": lab.objective_text},
            "parameters": _parameters(t, lab),
            "study_seed": t.seed,
            "trials": {"complete": t.size, "failed": t.n_failed, "total": t.size + t.n_failed},
            "failures": [{"trial_number": number, "error": error} for number, error in t.failures],
            "evaluation_seeds": [s for s in t.seeds if s is not None],
            "scenario": shared,
            "scenario_runs_read": read,
        }
        if t.is_family_study and shared is None:
            entry["scenario_note"] = ("no trial names a run directory with a readable checkpoint.h5, "
                                      "so the scenario is not known")
        studies[t.name] = entry
    seeds = [r.summary.get("seed") for r in reference_runs]
    for t in reference_traces:
        seeds += [s for s in t.seeds if s is not None]
    n_unconfined = len(reference_runs) + sum(t.size for t in reference_traces)
    unconfined = {"runs": n_unconfined, "seeds": seeds, "scenario": reference_facts} if n_unconfined else None
    return {"porofilm_version": version, "studies": studies, "unconfined": unconfined}


def _mismatch(study_facts: dict | None, reference_facts: dict | None) -> list[str]:
    if study_facts is None or reference_facts is None:
        return []
    return [k for k in COMPARED_FACTS if study_facts.get(k) != reference_facts.get(k)]


def _designs(trace: StudyTrace) -> list[tuple[float, float]]:
    return list(dict.fromkeys(zip(trace.n_unit.tolist(), trace.d_bar.tolist())))


def study_findings(trace: StudyTrace, unconfined_values: list[float], unconfined_seeds: list,
                   study_facts: dict | None, reference_facts: dict | None) -> dict:
    """What one study found: its best trial, the replicates of that design in the study, and
    for a family study the comparison with unconfined growth, the number of distinct designs
    whose mean beats it and the designs that were blocked (no particle in the objective
    region in any run)."""
    i = trace.best_index()
    out = {"best": {"value": float(trace.objective[i]), "params": trace.design_of(i), "iteration": i + 1,
                    "trial_number": trace.trial_numbers[i] if trace.trial_numbers else i,
                    "seed": trace.seeds[i] if trace.seeds else None}}
    if not trace.is_family_study:
        out["note"] = ("a test function has no unconfined reference" if trace.objective_kind == "test"
                       else "not a scaffold family's study, so it has no unconfined reference")
        return out
    n_best, d_best = float(trace.n_unit[i]), float(trace.d_bar[i])
    values, seeds = design_runs([trace], n_best, d_best)
    out["replicates"] = replicate_summary(values, seeds)
    designs = _designs(trace)
    runs = {d: design_runs([trace], *d)[0] for d in designs}
    means = {d: float(np.mean(v)) for d, v in runs.items()}
    blocked = [{"n_unit": int(n), "d_bar": d} for (n, d), v in runs.items() if all(x == 0 for x in v)]
    out["designs"] = {"evaluated": len(designs), "blocked": len(blocked), "blocked_designs": blocked}
    if not unconfined_values:
        out["unconfined"] = None
        out["note"] = "no unconfined runs were given, so the study is not compared with unconfined growth"
        return out
    out["unconfined"] = replicate_summary(unconfined_values, unconfined_seeds)
    differs = _mismatch(study_facts, reference_facts)
    if differs:
        out["against_unconfined"] = None
        out["note"] = ("the unconfined runs used another scenario (" + ", ".join(differs)
                       + " differ), so the study is not compared with them")
        return out
    reference = out["unconfined"]["mean"]
    beats = [d for d, m in means.items() if (m > reference if trace.maximize else m < reference)]
    out["designs"]["beat_unconfined"] = len(beats)
    interval = difference_interval(values, unconfined_values)
    interval["percent"] = (interval["difference"] / reference * 100.0) if reference != 0 else None
    interval["scenario_checked"] = study_facts is not None and reference_facts is not None
    out["against_unconfined"] = interval
    return out


def findings_block(traces: list[StudyTrace], reference_runs: list[RunOutput],
                   reference_traces: list[StudyTrace], facts: dict[str, tuple],
                   reference_facts: dict | None, comparisons: list[dict]) -> dict:
    """What the report's studies found: per study (study_findings) and the comparisons of
    two acquisition functions on one family (statistics.compare_studies rows)."""
    values = [float(r.summary["n_bio"]) for r in reference_runs if "n_bio" in r.summary]
    seeds = [r.summary.get("seed") for r in reference_runs if "n_bio" in r.summary]
    for t in reference_traces:
        values += [float(v) for v in t.objective]
        seeds += list(t.seeds)
    studies = {t.name: study_findings(t, values, seeds, facts.get(t.name, (None, 0))[0], reference_facts)
               for t in traces}
    return {"studies": studies, "acquisitions": list(comparisons)}


def _params_text(params: dict, labels: dict) -> str:
    return ", ".join(f"{labels.get(k, k)} {format_number(v)}" for k, v in params.items())


def _scenario_sentence(f: dict) -> str:
    box = f["box_um"]
    parts = [f"scenario {f['name']}"]
    if isinstance(box, list):
        periodic = " (x, y periodic)" if f.get("periodic_xy") == [True, True] else ""
        parts.append(f"box {' x '.join(format_number(v) for v in box)} um{periodic}")
    else:
        parts.append(f"box {box}")
    if isinstance(f.get("steps"), int):
        step = f"{f['steps']} steps"
        if f.get("dt_s") is not None:
            step += f" of {format_number(f['dt_s'])} s ({format_number(f['simulated_time_s'] / 3600)} h)"
        parts.append(step)
    parts.append(f"nutrients {f['nutrient_mode']}")
    if f.get("scaffold_contact"):
        parts.append(f"scaffold contact {f['scaffold_contact']}")
        if isinstance(f.get("material_region_um"), list):
            parts.append(f"scaffold in {region_text(f['material_region_um']).removeprefix('in ')}")
    parts.append(f"objective region {region_text(f['objective_region_um'], box).removeprefix('in ')}")
    inoc = f.get("inoculum")
    if isinstance(inoc, dict):
        where = f" in {region_text(inoc['region_um']).removeprefix('in ')}" if inoc.get("region_um") else ""
        parts.append(f"inoculum {inoc['count']} HET cells{where}")
    return ", ".join(parts)


def run_sentences(run: dict) -> list[str]:
    """The "What was run" sentences, from stats.json's ``run`` block alone."""
    lines = []
    for name, s in run["studies"].items():
        trials = s["trials"]
        failed = f"{trials['failed']} failed"
        errors = [f"trial {f['trial_number']}: {f['error']}" for f in s.get("failures", []) if f["error"]]
        if errors:
            failed += ", " + "; ".join(errors)
        text = (f"{name}: {s['description']}, acquisition {s['acquisition']}, study seed "
                f"{format_number(s['study_seed'])}; {_count(trials['total'], 'trial')} "
                f"({trials['complete']} completed, {failed})")
        seeds = s["evaluation_seeds"]
        if seeds:
            text += f", {len(set(seeds))} distinct evaluation seeds"
        bounds = []
        for p in s["parameters"]:
            kind = "integer " if p["integer"] else ""
            span = (f" in [{format_number(p['low'])}, {format_number(p['high'])}]"
                    if p["low"] is not None else "")
            bounds.append(f"{p['label']} {kind}{span}".replace("  ", " ").strip())
        if bounds:
            text += "; design variables " + ", ".join(bounds)
        lines.append(text + ".")
        if s["scenario"] is not None:
            lines.append(f"{name} ran {_scenario_sentence(s['scenario'])} "
                         f"(read from {s['scenario_runs_read']} run directories).")
        elif s.get("scenario_note"):
            lines.append(f"{name}: {s['scenario_note']}.")
        elif s["objective_kind"] == "test":
            lines.append(f"{name}: no simulation; the objective is the test function {s['family']}.")
    u = run.get("unconfined")
    if u:
        listed = [format_number(v) for v in u["seeds"] if v is not None]
        seeds = ("seed " if len(listed) == 1 else "seeds ") + ", ".join(listed)
        text = f"Unconfined reference: {_count(u['runs'], 'run')}" + (f" ({seeds})" if listed else "")
        if u["scenario"] is not None:
            text += f", {_scenario_sentence(u['scenario'])}"
        lines.append(text + ".")
    lines.append(f"Report written by porofilm {run['porofilm_version']}.")
    return lines


def findings_sentences(findings: dict, run: dict) -> list[str]:
    """The "What it found" sentences, from stats.json's ``findings`` and ``run`` blocks alone."""
    lines = []
    for name, f in findings["studies"].items():
        study = run["studies"].get(name, {})
        labels = {p["name"]: p["label"] for p in study.get("parameters", [])}
        objective = study.get("objective", {})
        unit = f" {objective['unit']}" if objective.get("unit") else ""
        best = f["best"]
        text = (f"{name}: the best trial (iteration {best['iteration']} of {study.get('trials', {}).get('complete')}) "
                f"gave {objective.get('name', 'objective')} "
                f"{format_number(best['value'])}{unit} at {_params_text(best['params'], labels)}")
        rep = f.get("replicates")
        if rep:
            spread = f", std {format_number(rep['std'])}" if rep["std"] is not None else ""
            text += f"; over the {_count(rep['n'], 'run')} of that design: mean {format_number(rep['mean'])}{spread}"
        lines.append(text + ".")
        unconfined = f.get("unconfined")
        against = f.get("against_unconfined")
        if unconfined and against:
            spread = f", std {format_number(unconfined['std'])}" if unconfined["std"] is not None else ""
            text = (f"{name} against unconfined growth (mean {format_number(unconfined['mean'])}{unit} over "
                    f"{_count(unconfined['n'], 'run')}{spread}): the best design's mean differs by "
                    f"{_signed(against['difference'])}{unit}")
            if against["percent"] is not None:
                text += f" ({_signed(against['percent'])} %)"
            if against["ci"] is not None:
                low, high = against["ci"]
                side = "above zero" if low > 0 else "below zero" if high < 0 else "includes zero"
                text += (f", {format_number(100 * against['level'])} % confidence interval "
                         f"{format_number(low)} to {format_number(high)} ({side})")
            if against.get("note"):
                text += f"; {against['note']}"
            if not against.get("scenario_checked", True):
                text += ("; the scenarios of the study and of the unconfined runs were not both recorded, "
                         "so they were not checked to match")
            lines.append(text + ".")
        designs = f.get("designs")
        if designs:
            parts = []
            if "beat_unconfined" in designs:
                better = "higher" if study.get("direction", "maximize") == "maximize" else "lower"
                parts.append(f"{designs['beat_unconfined']} of {designs['evaluated']} designs evaluated "
                             f"gave a {better} mean than unconfined growth")
            if designs["blocked"]:
                listed = "; ".join(_params_text(d, labels) for d in designs["blocked_designs"])
                parts.append(f"{designs['blocked']} of {designs['evaluated']} designs were blocked "
                             f"(no particle in the objective region in any run): {listed}")
            else:
                parts.append(f"none of the {_count(designs['evaluated'], 'design')} was blocked (each put "
                             "particles in the objective region)")
            lines.append(f"{name}: " + "; ".join(parts) + ".")
        if f.get("note"):
            lines.append(f"{name}: {f['note']}.")
    for c in findings.get("acquisitions", []):
        parts = []
        for key, what in (("mean_higher_percent", "sampled mean"), ("variance_higher_percent", "variance"),
                          ("best_higher_percent", "best trial")):
            value = c.get(key)
            if value is not None:
                word = "higher" if value >= 0 else "lower"
                parts.append(f"{what} {format_number(abs(value))} % {word}")
        if parts:
            lines.append(f"{c['study']} against {c['reference']} ({c['family']}): " + ", ".join(parts) + ".")
    return lines
