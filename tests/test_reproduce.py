"""The demo end to end (a tiny study, a reference, the report) and resuming it."""

import json

from porofilm.reproduce import PLANS, _sweep_values, demo


def test_sweep_values_cover_the_range():
    assert _sweep_values(1, 15, 5, True) == (1, 4, 8, 12, 15)  # 4.5 and 11.5 round to even
    assert _sweep_values(0.1, 0.9, 5, False) == (0.1, 0.3, 0.5, 0.7, 0.9)


def test_paper_plan_uses_the_papers_budgets():
    budgets = {(s.family, s.acquisition): s.budget for s in PLANS["paper"].studies}
    assert budgets == {("membrane", "ei"): 500, ("membrane", "ucb"): 500, ("lattice", "ei"): 300, ("spheres", "ei"): 500}


def test_demo_writes_a_report_and_resumes_without_rerunning(tmp_path):
    messages = []
    index = demo(tmp_path, budget=3, say=messages.append)
    assert index.exists()
    stats = json.loads((index.parent / "stats.json").read_text())
    study = stats["studies"]["membrane-lognei"]
    assert study["n_complete"] == 3
    assert study["max"] >= study["mean"] >= study["min"] >= 0
    growth = stats["growth_comparison"]  # the best membrane against unconfined growth
    assert growth["design"].startswith("membrane") and len(growth["reference_seeds"]) == 1
    assert growth["design_regions"]["step"] and growth["crossover"]["last_step"] is not None
    runs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(runs) == 4  # three designs and one unconfined reference
    stamps = {p: (tmp_path / "runs" / p / "summary.json").stat().st_mtime_ns for p in runs}
    demo(tmp_path, budget=3, say=messages.append)
    assert {p: (tmp_path / "runs" / p / "summary.json").stat().st_mtime_ns for p in runs} == stamps


def test_budget_fraction_scales_every_study_and_keeps_bayesian_steps():
    plan = PLANS["paper"].with_budget_fraction(0.134)
    budgets = {s.name: s.budget for s in plan.studies}
    assert budgets == {"membrane-ei": 67, "membrane-ucb": 67, "lattice-ei": 40, "spheres-ei": 67}
    tiny = PLANS["paper"].with_budget_fraction(0.001)
    assert all(s.budget == PLANS["paper"].n_init + 2 for s in tiny.studies)
    assert plan.control_sweeps == PLANS["paper"].control_sweeps


def test_every_reproduction_scale_replicates_its_optima():
    assert PLANS["paper"].optimum_replicates >= 3 and PLANS["quick"].optimum_replicates >= 3
