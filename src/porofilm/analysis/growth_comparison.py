"""A design's growth against unconfined growth: where the totals cross, and where the
particles are at one step (the paper's Figure 8: total particles against step, counts in z
slices at step 12000).

Both sides may have several runs (replicate seeds); totals are compared as means over each
side's runs at the biology steps they all recorded.
"""

from __future__ import annotations

import numpy as np

from porofilm.analysis.run_results import RunOutput, particles_against_step, z_slice_counts

REGION_KEYS = {"initial": "initial_z_m", "material": "material_z_m", "objective": "objective_z_m"}


def mean_totals(runs: list[RunOutput]) -> tuple[np.ndarray, np.ndarray]:
    """(steps, mean total particles over ``runs``) at the steps every run recorded, shapes
    (n_steps,)."""
    histories = [particles_against_step(run) for run in runs]
    common = histories[0][0]
    for steps, _ in histories[1:]:
        common = np.intersect1d(common, steps)
    totals = [total[np.searchsorted(steps, common)] for steps, total in histories]
    return common, np.mean(totals, axis=0)


def crossover(design_runs: list[RunOutput], reference_runs: list[RunOutput]) -> dict:
    """Where the design's mean total overtakes the reference's for good.

    Returns ``design_ahead_from`` (the first recorded step from which the design's mean total
    exceeds the reference's at every later step, or None if it is not ahead at the end),
    ``reference_ahead_until`` (the last step before it at which the reference led or tied,
    or None), ``first_reference_lead`` (the first step at which the reference led, or None),
    and both mean totals at the last common step.
    """
    design_steps, design_total = mean_totals(design_runs)
    reference_steps, reference_total = mean_totals(reference_runs)
    steps = np.intersect1d(design_steps, reference_steps)
    design = design_total[np.searchsorted(design_steps, steps)]
    reference = reference_total[np.searchsorted(reference_steps, steps)]
    ahead = design > reference
    behind = np.flatnonzero(~ahead)
    if ahead.size == 0 or not ahead[-1]:
        ahead_from = None
    else:
        ahead_from = int(steps[behind[-1] + 1]) if behind.size else int(steps[0])
    lead = np.flatnonzero(reference > design)
    return {
        "design_ahead_from": ahead_from,
        "reference_ahead_until": int(steps[behind[-1]]) if behind.size and ahead_from is not None else None,
        "first_reference_lead": int(steps[lead[0]]) if lead.size else None,
        "last_step": int(steps[-1]) if steps.size else None,
        "design_total_at_end": float(design[-1]) if steps.size else None,
        "reference_total_at_end": float(reference[-1]) if steps.size else None,
    }


def region_counts(run: RunOutput, step: int) -> dict:
    """Particles per region of the run's scenario at the recorded step nearest to ``step``,
    from its 100-slice z-profile: {"step", "initial", "material", "objective"} (a slice is
    counted in the region holding its centre)."""
    if run.scenario is None:
        raise ValueError(f"run {run.path} has no readable scenario (checkpoint.h5)")
    chosen, centres, counts = z_slice_counts(run, step)
    regions = run.scenario["regions"]
    result = {"step": chosen}
    for name, key in REGION_KEYS.items():
        low, high = regions[key]
        inside = (centres >= low) & (centres < high)
        result[name] = int(counts[inside].sum())
    return result


def _mean_counts(runs: list[RunOutput], step: int) -> dict:
    counts = [region_counts(run, step) for run in runs]
    return {
        "step": sorted({c["step"] for c in counts}),
        "n": len(counts),
        **{name: float(np.mean([c[name] for c in counts])) for name in REGION_KEYS},
        **{f"{name}_runs": [c[name] for c in counts] for name in REGION_KEYS},
    }


def comparable(runs: list[RunOutput]) -> list[RunOutput]:
    """The runs that hold what a comparison reads: a time series, a z-profile and a scenario."""
    return [run for run in runs if run.timeseries is not None and run.zprofile is not None
            and run.scenario is not None]


def first_design_runs(runs: list[RunOutput]) -> list[RunOutput]:
    """The runs of the first scaffold design (family, N_unit, D) among ``runs``, in order."""
    def design(run):
        s = run.summary
        return (s.get("family"), s.get("n_unit"), s.get("d_bar"))

    scaffolded = [run for run in comparable(runs) if run.summary.get("family") not in (None, "unconfined", "none")]
    return [run for run in scaffolded if design(run) == design(scaffolded[0])] if scaffolded else []


def growth_against_reference(design_runs: list[RunOutput], reference_runs: list[RunOutput],
                             profile_step: int) -> dict:
    """The comparison block of a report: the design runs' label, the crossover
    (:func:`crossover`) and the mean region counts of each side at ``profile_step``."""
    return {
        "design": design_runs[0].label.split(" (seed")[0],
        "design_seeds": [run.summary.get("seed") for run in design_runs],
        "reference_seeds": [run.summary.get("seed") for run in reference_runs],
        "crossover": crossover(design_runs, reference_runs),
        "design_regions": _mean_counts(design_runs, profile_step),
        "reference_regions": _mean_counts(reference_runs, profile_step),
    }
