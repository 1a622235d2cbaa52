"""The report's "What was run" and "What it found" blocks, the study's own labels, direction
and target region, and the figure rules (bars from zero, legends outside the data)."""

import copy
import json
import math
import re

import numpy as np
import pytest
from analysis_fixtures import add_study_with_runs, add_test_function_study, write_unconfined_run

from porofilm import __version__
from porofilm.analysis.design_space import PAPER_BOX_M, default_target, family_bounds, target_on_box
from porofilm.analysis.findings import findings_sentences, format_number, run_sentences
from porofilm.analysis.report import build_report
from porofilm.analysis.run_results import read_run
from porofilm.analysis.statistics import difference_interval
from porofilm.analysis.trace import load_study

BEST = (4, 0.3)
TRIALS = [(4, 0.3, 900, 11), (2, 0.1, 0, 14), (4, 0.3, 1100, 12), (10, 0.8, 300, 16),
          (6, 0.5, 0, 15), (4, 0.3, 1000, 13)]
UNCONFINED = {1: 0, 2: 20}


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    root = tmp_path_factory.mktemp("quick")
    storage = f"sqlite:///{root / 'studies.db'}"
    add_study_with_runs(storage, root / "runs", "membrane-logei", TRIALS)
    references = [read_run(write_unconfined_run(root / "runs" / f"unconfined_s{s}", seed=s, n_bio=v))
                  for s, v in UNCONFINED.items()]
    trace = load_study(storage, "membrane-logei")
    shown = [read_run(trace.run_dirs[trace.best_index()]), references[0]]
    stats = build_report([trace], root / "report", reference_runs=references, runs=shown, zprofile_step=11000)
    return {"stats": stats, "out": root / "report", "trace": trace}


def _designs():
    designs = {}
    for n, d, value, _ in TRIALS:
        designs.setdefault((n, d), []).append(value)
    return designs


def test_what_was_run_comes_from_the_run_directories(quick_report):
    stats = quick_report["stats"]
    run = stats["run"]["studies"]["membrane-logei"]
    scenario = run["scenario"]
    assert scenario["box_um"] == [20, 20, 50]
    assert scenario["steps"] == 12000 and scenario["nutrient_mode"] == "nufeb"
    assert scenario["scaffold_contact"] == "nufeb"
    assert scenario["objective_region_um"] == [37.5, 50]
    assert scenario["inoculum"] == {"count": 160, "region_um": [0, 12.5]}
    assert run["scenario_runs_read"] == len(TRIALS)
    assert sorted(run["evaluation_seeds"]) == sorted(t[3] for t in TRIALS)
    assert run["trials"] == {"complete": len(TRIALS), "failed": 0, "total": len(TRIALS)}
    assert run["direction"] == "maximize" and run["objective"]["name"] == "N_bio"
    assert stats["run"]["porofilm_version"] == __version__
    assert stats["run"]["unconfined"]["seeds"] == list(UNCONFINED)
    # The study's attributes leave steps unset; the report takes them from the runs.
    assert stats["studies"]["membrane-logei"]["steps"] == 12000


def test_what_it_found_against_unconfined_growth(quick_report):
    from scipy.stats import ttest_ind

    found = quick_report["stats"]["findings"]["studies"]["membrane-logei"]
    designs = _designs()
    replicates = designs[BEST]
    assert found["best"]["value"] == max(t[2] for t in TRIALS)
    assert found["best"]["params"] == {"n_unit": BEST[0], "d_bar": BEST[1]}
    assert found["replicates"]["n"] == len(replicates)
    assert found["replicates"]["mean"] == pytest.approx(np.mean(replicates))
    assert found["replicates"]["std"] == pytest.approx(np.std(replicates, ddof=1))
    unconfined = list(UNCONFINED.values())
    assert found["unconfined"]["mean"] == pytest.approx(np.mean(unconfined))
    against = found["against_unconfined"]
    assert against["difference"] == pytest.approx(np.mean(replicates) - np.mean(unconfined))
    expected = ttest_ind(replicates, unconfined, equal_var=False).confidence_interval(0.95)
    assert against["ci"] == pytest.approx([expected.low, expected.high])
    beat = sum(np.mean(v) > np.mean(unconfined) for v in designs.values())
    blocked = [k for k, v in designs.items() if all(x == 0 for x in v)]
    assert found["designs"]["evaluated"] == len(designs)
    assert found["designs"]["beat_unconfined"] == beat
    assert found["designs"]["blocked"] == len(blocked)
    assert sorted((b["n_unit"], b["d_bar"]) for b in found["designs"]["blocked_designs"]) == sorted(blocked)


def test_sentences_are_written_from_the_numbers(quick_report):
    stats = quick_report["stats"]
    text = " ".join(stats["findings"]["text"])
    found = stats["findings"]["studies"]["membrane-logei"]
    assert format_number(found["best"]["value"]) in text
    assert format_number(found["against_unconfined"]["ci"][0]) in text
    assert f"{found['designs']['beat_unconfined']} of {found['designs']['evaluated']} designs" in text
    run_text = " ".join(stats["run"]["text"])
    assert "box 20 x 20 x 50 um" in run_text and "12000 steps" in run_text
    changed = copy.deepcopy(stats["run"])
    changed["studies"]["membrane-logei"]["scenario"].update(box_um=[30, 30, 50], steps=777)
    changed["unconfined"]["scenario"].update(box_um=[30, 30, 50], steps=777)
    new_text = " ".join(run_sentences(changed))
    assert "box 30 x 30 x 50 um" in new_text and "777 steps" in new_text and "12000 steps" not in new_text
    findings = copy.deepcopy(stats["findings"])
    findings["studies"]["membrane-logei"]["best"]["value"] = 4321.0
    assert "N_bio 4321 particles" in " ".join(findings_sentences(findings, stats["run"]))


def test_the_target_region_follows_the_studys_box(quick_report):
    entry = quick_report["stats"]["studies"]["membrane-logei"]["target_region"]
    base = default_target("membrane")
    scale = 20e-6 / PAPER_BOX_M[0]
    assert entry["n_unit"] == [math.ceil(base.n_lo * scale), math.floor(base.n_hi * scale)]
    assert entry["d_bar"] == [base.d_lo, base.d_hi]
    assert "20 um box" in entry["basis"]
    # Six samples in a region of under 2 % of the design space: fewer than one expected.
    assert entry["expected_uniform"] < 1 and entry["improvement_percent"] is None and entry["note"]
    assert not any(f["id"] == "fig4_target_efficiency" for f in quick_report["stats"]["figures"])


def test_target_on_other_boxes():
    assert target_on_box("spheres", PAPER_BOX_M).region == default_target("spheres")
    assert target_on_box("spheres", None).region == default_target("spheres")
    taller = target_on_box("lattice", (50e-6, 50e-6, 80e-6))
    assert taller.region is None and "80 um high" in taller.basis
    narrow = target_on_box("membrane", (5e-6, 5e-6, 50e-6), family_bounds("membrane"))
    assert narrow.region is None and "fewer than two" in narrow.basis


def test_captions_and_tables_use_the_recorded_values(quick_report):
    stats, out = quick_report["stats"], quick_report["out"]
    html = (out / "index.html").read_text()
    assert [r["zprofile_step"] for r in stats["runs"]] == [12000, 12000]
    assert "at step 12000 (the recorded step nearest to 11000)" in html
    assert stats["runs"][0]["final_particles"] == int(stats["runs"][0]["final_particles"])
    tables = re.findall(r"<table>.*?</table>", html, flags=re.S)
    assert tables and not any(re.search(r"\d,\d{3}", t) for t in tables)
    assert not any(re.search(r">\d+\.0<", t) for t in tables)
    assert "id='what-was-run'" in html and "id='what-it-found'" in html
    assert html.index("id='what-was-run'") < html.index("id='what-it-found'") < html.index("<h3>Studies")


def test_best_design_bars_start_at_zero_with_error_bars_only_for_replicates(quick_report):
    from matplotlib.container import ErrorbarContainer

    from porofilm.analysis.drawing import draw_best_designs

    table = quick_report["stats"]["best_designs"]
    (row,) = table["rows"]
    assert row["replicates_n"] == len(_designs()[BEST])
    figure = draw_best_designs(table)
    ax = figure.axes[0]
    assert ax.get_ylim()[0] == 0
    bars = [row["replicates_n"], table["unconfined"]["n"]]
    assert sum(isinstance(c, ErrorbarContainer) for c in ax.containers) == sum(n > 1 for n in bars)
    texts = [t.get_text() for t in ax.texts]
    assert all(any(f"n = {n}" in t for t in texts) for n in bars)
    single = copy.deepcopy(table)
    single["rows"][0].update(replicates_n=1, replicates_std=None)
    single["unconfined"].update(n=1, std=None)
    ax = draw_best_designs(single).axes[0]
    assert not any(isinstance(c, ErrorbarContainer) for c in ax.containers)


def test_history_legend_lies_outside_the_panels(quick_report):
    from porofilm.analysis.drawing import draw_histories
    from porofilm.analysis.figure_data import objective_histories, objectives_by_acquisition

    trace = quick_report["trace"]
    figure = draw_histories(objective_histories([trace]), objectives_by_acquisition([trace]))
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    assert all(ax.get_legend() is None for ax in figure.axes)
    (legend,) = figure.legends
    box = legend.get_window_extent(renderer)
    assert not any(box.overlaps(ax.get_window_extent(renderer)) for ax in figure.axes)


@pytest.fixture(scope="module")
def minimize_report(tmp_path_factory):
    root = tmp_path_factory.mktemp("branin")
    storage = f"sqlite:///{root / 'b.db'}"
    rng = np.random.default_rng(5)
    points = [(int(rng.integers(1, 16)), float(rng.uniform(0, 15))) for _ in range(12)]
    values = [abs(n - 9) * 10.0 + (d - 3.0) ** 2 + 0.5 for n, d in points]
    add_test_function_study(storage, "branin-mi-logei-seed0", [(n, d, v) for (n, d), v in zip(points, values)])
    trace = load_study(storage, "branin-mi-logei-seed0")
    stats = build_report([trace], root / "report")
    return {"stats": stats, "values": values, "points": points, "out": root / "report", "trace": trace}


def test_a_minimize_test_function_study_is_drawn_and_summarized_as_such(minimize_report):
    stats, values = minimize_report["stats"], minimize_report["values"]
    entry = stats["studies"]["branin-mi-logei-seed0"]
    assert entry["best_trial"]["objective"] == min(values)
    assert entry["best_posterior_mean"]["value"] <= entry["mean"]
    found = stats["findings"]["studies"]["branin-mi-logei-seed0"]
    best = int(np.argmin(values))
    assert found["best"]["value"] == min(values)
    assert found["best"]["params"] == {"n_unit": minimize_report["points"][best][0],
                                       "d_bar": minimize_report["points"][best][1]}
    assert "unconfined" not in found and "test function" in found["note"]
    assert stats["best_designs"]["rows"] == []
    assert "target_region" not in entry
    run = stats["run"]["studies"]["branin-mi-logei-seed0"]
    assert run["description"] == "test function branin-mi, minimized" and run["scenario"] is None
    assert [p["name"] for p in run["parameters"]] == ["n_unit", "d_bar"]
    assert run["parameters"][1]["high"] == 15.0
    html = (minimize_report["out"] / "index.html").read_text()
    assert "N_bio" not in html and "unit cells per side" not in html
    assert "running minimum" in html


def test_running_best_follows_the_direction(minimize_report):
    trace = minimize_report["trace"]
    assert np.array_equal(trace.running_best(), np.minimum.accumulate(minimize_report["values"]))


def test_difference_interval_needs_two_runs_a_side():
    one = difference_interval([5.0], [1.0, 2.0])
    assert one["ci"] is None and one["difference"] == pytest.approx(3.5) and "two of each" in one["note"]


@pytest.mark.parametrize(("value", "text"), [(12702.0, "12702"), (2968811710, "2968811710"), (0.5, "0.5"),
                                             (38.12293, "38.12"), (None, "–"), (float("nan"), "–")])
def test_numbers_print_as_integers_where_they_are(value, text):
    assert format_number(value) == text


def test_stats_json_holds_the_blocks(quick_report):
    written = json.loads((quick_report["out"] / "stats.json").read_text())
    assert set(written["run"]) == {"porofilm_version", "studies", "unconfined", "text"}
    assert set(written["findings"]) == {"studies", "acquisitions", "text"}


def test_a_study_too_short_for_the_gp_map_says_so(tmp_path):
    storage = f"sqlite:///{tmp_path / 's.db'}"
    trials = TRIALS[:2]
    add_study_with_runs(storage, tmp_path / "runs", "membrane-short", trials)
    stats = build_report([load_study(storage, "membrane-short")], tmp_path / "report")
    entry = stats["studies"]["membrane-short"]
    assert f"{len(trials)} completed trials" in entry["design_space_note"]
    assert not any(f["id"].startswith("fig1_") for f in stats["figures"])
    assert entry["design_space_note"] in (tmp_path / "report" / "index.html").read_text()


def test_unconfined_runs_of_another_scenario_are_not_compared(tmp_path):
    storage = f"sqlite:///{tmp_path / 's.db'}"
    add_study_with_runs(storage, tmp_path / "runs", "membrane-logei", TRIALS)
    other = read_run(write_unconfined_run(tmp_path / "runs" / "unconfined_paper", seed=1, n_bio=5,
                                          box_m=PAPER_BOX_M, steps=15000))
    stats = build_report([load_study(storage, "membrane-logei")], tmp_path / "report", reference_runs=[other])
    found = stats["findings"]["studies"]["membrane-logei"]
    assert found["against_unconfined"] is None
    assert "box_um" in found["note"] and "steps" in found["note"]
    assert "beat_unconfined" not in found["designs"]
    assert any(found["note"] in line for line in stats["findings"]["text"])
