from pathlib import Path

import numpy as np
import pytest

from porofilm.analysis.growth_comparison import crossover, growth_against_reference, region_counts
from porofilm.analysis.run_results import RunOutput

REGIONS = {"initial_z_m": [0.0, 10e-6], "material_z_m": [10e-6, 30e-6], "objective_z_m": [30e-6, 40e-6]}
STEPS = np.arange(0, 1100, 100.0)


def run(totals, slice_counts=None, seed=1, family="membrane"):
    """A run whose total particles are ``totals`` at STEPS and whose z-profile at step 1000 is
    ``slice_counts`` over 100 slices of a 40 um box."""
    timeseries = {"step": STEPS, "n_het": np.asarray(totals, float), "n_eps": np.zeros(len(STEPS))}
    profile = None
    if slice_counts is not None:
        edges = np.linspace(0.0, 40e-6, 101)
        profile = {"step": np.full(100, 1000.0), "z_lo_m": edges[:-1], "z_hi_m": edges[1:],
                   "n_total": np.asarray(slice_counts, float)}
    summary = {"family": family, "n_unit": 10, "d_bar": 0.5, "seed": seed}
    if family == "unconfined":
        summary = {"family": "unconfined", "seed": seed}
    return RunOutput(Path(f"run{seed}"), summary, timeseries, profile, (), {"regions": REGIONS})


def test_crossover_is_the_step_from_which_the_design_stays_ahead():
    reference = [run(STEPS + 10), run(STEPS + 30, seed=2)]  # mean STEPS + 20
    # behind until step 300, level at 400, briefly ahead at 500, behind at 600, ahead from 700
    design = np.array(STEPS + 20)
    design[:4] -= 50
    design[5] += 5
    design[6] -= 1
    design[7:] += 100
    result = crossover([run(design)], reference)
    assert result["design_ahead_from"] == 700
    assert result["reference_ahead_until"] == 600
    assert result["first_reference_lead"] == 0
    assert result["design_total_at_end"] == pytest.approx(STEPS[-1] + 120)
    assert result["reference_total_at_end"] == pytest.approx(STEPS[-1] + 20)


def test_no_crossover_when_the_design_ends_behind():
    result = crossover([run(STEPS)], [run(STEPS + 1, family="unconfined")])
    assert result["design_ahead_from"] is None
    assert result["reference_ahead_until"] is None


def test_region_counts_sum_the_slices_whose_centres_lie_in_each_region():
    counts = np.arange(100)
    counts_by_region = region_counts(run(STEPS, counts), 12000)
    # slices are 0.4 um: initial holds slices 0..24, material 25..74, objective 75..99
    assert counts_by_region == {"step": 1000, "initial": sum(range(25)), "material": sum(range(25, 75)),
                                "objective": sum(range(75, 100))}


def test_comparison_block_averages_each_side_over_its_runs():
    ones = np.ones(100)
    block = growth_against_reference([run(STEPS + 5, ones), run(STEPS + 7, 3 * ones, seed=2)],
                                     [run(STEPS, ones, family="unconfined")], 1000)
    assert block["design_seeds"] == [1, 2]
    assert block["design_regions"]["objective"] == pytest.approx(50.0)  # (25 + 75) / 2
    assert block["design_regions"]["objective_runs"] == [25, 75]
    assert block["reference_regions"]["material"] == pytest.approx(50.0)
    assert block["crossover"]["design_ahead_from"] == 0


def test_report_compares_the_shown_design_with_the_unconfined_references(tmp_path):
    from analysis_fixtures import scenario_mapping, write_checkpoint_scenario, write_run, write_unconfined_run

    from porofilm.analysis.report import build_report
    from porofilm.analysis.run_results import read_run

    designs = []
    for seed in (1, 2):  # two runs of the design, growing faster than the references
        path = write_run(tmp_path / f"membrane_s{seed}", family="membrane", n_unit=10, d_bar=0.5, seed=seed,
                         growth=1.5, images=False)
        write_checkpoint_scenario(path, scenario_mapping(seed=seed, n_unit=10, d_bar=0.5))
        designs.append(read_run(path))
    other = write_run(tmp_path / "other", family="membrane", n_unit=4, d_bar=0.3, seed=3, images=False)
    write_checkpoint_scenario(other, scenario_mapping(seed=3))
    references = [read_run(write_unconfined_run(tmp_path / f"unconfined_s{s}", seed=s, n_bio=0)) for s in (1, 2)]
    stats = build_report([], tmp_path / "report", runs=[*designs, read_run(other)], reference_runs=references)
    block = stats["growth_comparison"]
    assert block["design_seeds"] == [1, 2] and block["reference_seeds"] == [1, 2]
    assert block["crossover"]["design_ahead_from"] == 100  # level at step 0, ahead after
    # the fixture's profile at step 12000: 12 (100 - k) in slice k of 0.5 um
    assert block["design_regions"]["objective"] == sum(12 * (100 - k) for k in range(75, 100))
    assert "Against unconfined growth" in (tmp_path / "report" / "index.html").read_text()
