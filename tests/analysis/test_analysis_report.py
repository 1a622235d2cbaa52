import json
import sys
import types

import numpy as np
import optuna
import pytest
import typer
from analysis_fixtures import add_family_study, smooth_objective, write_run
from typer.testing import CliRunner

from porofilm.analysis.characterize import characterize
from porofilm.commands.characterize import characterize_command, parse_sweep
from porofilm.commands.report import report_command
from porofilm.analysis.design_space import default_target, family_bounds
from porofilm.analysis.findings import format_number
from porofilm.errors import InputError

app = typer.Typer()
app.command("report")(report_command)
app.command("characterize")(characterize_command)
runner = CliRunner()


def _replicate_best(study, extra: list[float]) -> tuple[dict, list[float], list[int]]:
    best = study.best_trial
    seeds = [best.user_attrs["seed"]]
    for k, value in enumerate(extra):
        study.add_trial(optuna.trial.create_trial(
            params=best.params, distributions=best.distributions, value=value,
            user_attrs={"seed": 5000 + k}))
        seeds.append(5000 + k)
    return best.params, [best.value, *extra], seeds


@pytest.fixture(scope="module")
def lattice_report(tmp_path_factory):
    root = tmp_path_factory.mktemp("lattice")
    storage = f"sqlite:///{root / 'studies.db'}"
    ei, _ = add_family_study(storage, "lattice-ei", "ei", seed=1, count=40, failures=2)
    ucb, _ = add_family_study(storage, "lattice-ucb", "ucb", seed=2, count=40, spread=600.0)
    best = max((ei, ucb), key=lambda study: study.best_value)
    params, replicate_values, seeds = _replicate_best(best, [best.best_value - 100, best.best_value - 400])
    sweep = [4, 8, 12]

    characterize(lambda p, s: smooth_objective(p["n_unit"], p["d_bar"]) + s, "lattice",
                 {"d_bar": 0.4}, ("n_unit", sweep), storage, "lattice-sweep", seed=7, replicates=2)
    reference = [write_run(root / f"unconfined{s}", family="unconfined", n_unit=None, d_bar=None,
                           seed=s, n_bio=28000 + 100 * s, images=False) for s in (1, 2)]
    shown = [write_run(root / "best", growth=1.2), write_run(root / "other", growth=0.8, seed=2)]
    out = root / "report"
    args = ["report", "--storage", storage, "--out", str(out)]
    for path in reference:
        args += ["--reference-run", str(path)]
    for path in shown:
        args += ["--run", str(path)]
    result = runner.invoke(app, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    stats = json.loads((out / "stats.json").read_text())
    return {"out": out, "stats": stats, "storage": storage, "best_params": params,
            "replicates": replicate_values, "seeds": seeds}


def test_study_statistics_match_the_stored_trials(lattice_report):
    stats = lattice_report["stats"]["studies"]
    assert set(stats) == {"lattice-ei", "lattice-ucb"}
    for name, entry in stats.items():
        study = optuna.load_study(study_name=name, storage=lattice_report["storage"])
        complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        values = np.array([t.value for t in complete])
        assert entry["n_complete"] == len(complete)
        assert entry["mean"] == pytest.approx(values.mean())
        assert entry["variance"] == pytest.approx(values.var(ddof=1))
        assert entry["best_trial"]["objective"] == pytest.approx(values.max())
        n = np.array([t.params["n_unit"] for t in complete])[-100:]
        d = np.array([t.params["d_bar"] for t in complete])[-100:]
        region = entry["target_region"]
        assert region["observed"] == int(default_target("lattice").contains(n, d).sum())
        assert region["expected_uniform"] == pytest.approx(len(n) * 9 / 14 * 0.5)
        # The GP's best posterior mean lies near the smooth objective's optimum (n 4, D 0.4).
        assert abs(entry["best_posterior_mean"]["n_unit"] - 4) <= 2
        assert entry["best_posterior_mean"]["value"] == pytest.approx(30000, abs=800)
    assert stats["lattice-ei"]["n_failed"] == 2 and stats["lattice-ucb"]["n_failed"] == 0
    run = lattice_report["stats"]["run"]["studies"]["lattice-ei"]
    assert run["scenario"] is None and "not known" in run["scenario_note"]
    assert "paper's box is assumed" in stats["lattice-ei"]["target_region"]["basis"]
    failures = run["failures"]
    assert [f["error"] for f in failures] == ["diverged", "diverged"]
    line = next(t for t in lattice_report["stats"]["run"]["text"] if t.startswith("lattice-ei:"))
    assert f"trial {failures[0]['trial_number']}: diverged" in line


def test_two_studies_are_compared(lattice_report):
    stats = lattice_report["stats"]
    (comparison,) = stats["comparisons"]
    ei, ucb = stats["studies"]["lattice-ei"], stats["studies"]["lattice-ucb"]
    assert comparison["reference"] == "lattice-ei" and comparison["study"] == "lattice-ucb"
    assert comparison["variance_higher_percent"] == pytest.approx((ucb["variance"] / ei["variance"] - 1) * 100)
    assert comparison["mean_higher_percent"] == pytest.approx((ucb["mean"] / ei["mean"] - 1) * 100)
    assert comparison["variance_higher_percent"] > 0  # the UCB study was given 3x the noise
    assert stats["findings"]["acquisitions"] == [comparison]
    line = next(t for t in stats["findings"]["text"] if t.startswith("lattice-ucb against lattice-ei"))
    assert f"variance {format_number(abs(comparison['variance_higher_percent']))} % higher" in line


def test_best_design_table_has_replicates_and_the_unconfined_reference(lattice_report):
    table = lattice_report["stats"]["best_designs"]
    (row,) = table["rows"]
    assert row["n_unit"] == lattice_report["best_params"]["n_unit"]
    assert row["replicates_n"] == 3
    assert row["replicates_mean"] == pytest.approx(np.mean(lattice_report["replicates"]))
    assert row["replicates_std"] == pytest.approx(np.std(lattice_report["replicates"], ddof=1))
    assert sorted(row["replicates_seeds"]) == sorted(lattice_report["seeds"])
    assert table["unconfined"]["mean"] == pytest.approx(28150.0)
    assert row["improvement_percent"] == pytest.approx((row["replicates_mean"] / 28150.0 - 1) * 100)


def test_characterization_and_runs_are_reported(lattice_report):
    stats = lattice_report["stats"]
    (sweep,) = stats["characterization"]
    assert sweep["values"] == [4, 8, 12] and sweep["n_runs"] == 6
    expected = [smooth_objective(n, 0.4) + 7.5 for n in (4, 8, 12)]
    assert sweep["mean"] == pytest.approx(expected)
    assert sweep["std"] == pytest.approx([np.std([0, 1], ddof=1)] * 3)
    finals = [r["final_particles"] for r in stats["runs"]]
    assert finals == [round(1000 * np.exp(1.2)), round(1000 * np.exp(0.8))]
    assert [r["zprofile_step"] for r in stats["runs"]] == [12000, 12000]
    assert len(stats["run_images"]) == 4


def test_every_figure_exists_as_png_and_pdf(lattice_report):
    import matplotlib.image

    out, stats = lattice_report["out"], lattice_report["stats"]
    ids = {f["id"] for f in stats["figures"]}
    for prefix in ("fig1_", "fig2_", "fig3_", "fig3c_", "fig4_", "fig5_", "fig6_", "fig7a_", "fig7b_"):
        assert any(i.startswith(prefix) for i in ids), prefix
    for figure in stats["figures"]:
        image = matplotlib.image.imread(out / figure["png"])
        assert image.shape[0] > 300 and image.shape[1] > 500
        assert image[..., :3].std() > 0.02  # not a blank canvas
        assert (out / figure["pdf"]).read_bytes().startswith(b"%PDF")


def test_index_is_self_contained(lattice_report):
    html = (lattice_report["out"] / "index.html").read_text()
    assert "http://" not in html and "https://" not in html
    sources = html.count("<img ")
    assert sources == html.count("src='data:image/png;base64,")
    assert sources == len(lattice_report["stats"]["figures"]) + len(lattice_report["stats"]["run_images"])
    for figure in lattice_report["stats"]["figures"]:
        assert f"id='{figure['id']}'" in html


def test_report_from_the_seed_trace_through_the_command(tmp_path, seed_trace_path):
    out = tmp_path / "report"
    result = runner.invoke(app, ["report", "--trace", str(seed_trace_path), "--family", "spheres",
                                 "--acquisition", "ei", "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    entry = json.loads((out / "stats.json").read_text())["studies"]["porous3d_ei_trace"]
    assert entry["target_region"]["observed"] == 89
    assert round(entry["target_region"]["expected_uniform"], 2) == 27.55
    assert round(entry["target_region"]["improvement_percent"], 2) == 223.04
    assert entry["best_trial"]["objective"] == 31152 and entry["best_trial"]["n_unit"] == 7
    assert round(entry["best_trial"]["d_bar"], 3) == 1.108
    # The robust GP incumbent sits at the seed study's optimum, N_unit 7, D ~1.1.
    assert entry["best_posterior_mean"]["n_unit"] == 7
    assert abs(entry["best_posterior_mean"]["d_bar"] - 1.1) < 0.02


def test_report_target_override(tmp_path, seed_trace_path):
    out = tmp_path / "r"
    result = runner.invoke(app, ["report", "--trace", str(seed_trace_path), "--family", "spheres",
                                 "--target", "n_unit=5:7,d_bar=1.0:1.2", "--out", str(out)],
                           catch_exceptions=False)
    assert result.exit_code == 0
    region = json.loads((out / "stats.json").read_text())["studies"]["porous3d_ei_trace"]["target_region"]
    assert region["n_unit"] == [5, 7] and region["expected_uniform"] == pytest.approx(100 * 2 / 14 * 0.2 / 0.7)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--trace", "x.csv"], "family"),
        (["--study-name", "a"], "storage"),
        (["--trace", "x.csv", "--family", "foam"], "family"),
        ([], "at least one"),
    ],
)
def test_report_bad_input_raises_input_error(tmp_path, args, match):
    result = runner.invoke(app, ["report", "--out", str(tmp_path / "o"), *args])
    assert isinstance(result.exception, InputError)
    assert match in str(result.exception)


def test_characterize_command_runs_the_family_objective(tmp_path, monkeypatch):
    calls = []

    def family_objective(family, *, steps, out_root, scenario=None):
        calls.append((family, steps, out_root))
        return lambda params, seed: 1000.0 * params["n_unit"] + seed

    monkeypatch.setitem(sys.modules, "porofilm.objective",
                        types.SimpleNamespace(family_objective=family_objective))
    storage = f"sqlite:///{tmp_path / 'c.db'}"
    result = runner.invoke(app, ["characterize", "--family", "spheres", "--fix", "d_bar=0.9",
                                 "--sweep", "n_unit=1:15", "--storage", storage, "--seed", "4",
                                 "--steps", "300", "--out-root", str(tmp_path / "runs"), "--workers", "1"],
                           catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert calls == [("spheres", 300, tmp_path / "runs")]
    study = optuna.load_study(study_name="characterize-spheres-d_bar0.9-n_unit", storage=storage)
    assert sorted(t.value for t in study.trials) == [1000.0 * n + 4 for n in range(1, 16)]
    bad = runner.invoke(app, ["characterize", "--family", "spheres", "--fix", "d_bar=1.5",
                              "--sweep", "n_unit=1:15", "--storage", storage])
    assert isinstance(bad.exception, InputError) and "[0.5, 1.2]" in str(bad.exception)


def test_characterize_through_an_executor_stores_the_same_trials_in_design_order(tmp_path):
    from porofilm.analysis.characterize import characterize
    from porofilm.optimize.executors import InlineExecutor

    class Shuffled(InlineExecutor):
        """Returns the finished evaluations newest first, as a pool may."""

        def poll(self, timeout):
            return list(reversed(super().poll(timeout)))

    def objective(params, seed):
        return 1000.0 * params["n_unit"] + seed

    executor = Shuffled()
    executor.capacity = 3
    values = []
    for name, kwargs in (("here", {}), ("pool", {"executor": executor})):
        study = characterize(objective, "spheres", {"d_bar": 0.9}, ("n_unit", [1, 2, 3, 4, 5]),
                             f"sqlite:///{tmp_path / 'c.db'}", name, seed=4, replicates=2, **kwargs)
        values.append([(t.params["n_unit"], t.user_attrs["replicate"], t.value) for t in study.trials])
    assert values[0] == values[1]
    assert values[0] == [(n, r, 1000.0 * n + 4 + r) for n in range(1, 6) for r in range(2)]


def test_sweep_syntax():
    assert parse_sweep("n_unit=1:15") == ("n_unit", list(range(1, 16)))
    name, values = parse_sweep("d_bar=0.1:0.9:9")
    assert name == "d_bar" and np.allclose(values, np.linspace(0.1, 0.9, 9))
    assert parse_sweep("d_bar=0.3,0.5") == ("d_bar", [0.3, 0.5])
    with pytest.raises(InputError, match="LO:HI"):
        parse_sweep("d_bar=0.9:0.1")
    with pytest.raises(InputError, match="integer"):
        parse_sweep("n_unit=1.5,2")
    assert family_bounds("spheres").d_max == 1.2


def test_a_test_objective_study_gets_statistics_without_design_figures(tmp_path):
    from optuna.distributions import FloatDistribution

    storage = f"sqlite:///{tmp_path / 't.db'}"
    study = optuna.create_study(storage=storage, study_name="branin", direction="minimize")
    for key, value in {"family": "branin", "acquisition": "logei", "direction": "minimize",
                       "objective_kind": "test"}.items():
        study.set_user_attr(key, value)
    dists = {"x0": FloatDistribution(-5, 10), "x1": FloatDistribution(0, 15)}
    values = [5.0, 2.0, 0.4, 3.0]
    for i, value in enumerate(values):
        study.add_trial(optuna.trial.create_trial(params={"x0": i, "x1": i}, distributions=dists,
                                                  value=value))
    out = tmp_path / "r"
    result = runner.invoke(app, ["report", "--storage", storage, "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0
    stats = json.loads((out / "stats.json").read_text())
    entry = stats["studies"]["branin"]
    assert entry["best_trial"]["objective"] == 0.4 and entry["best_trial"]["index"] == 2
    assert entry["best_trial"]["n_unit"] is None and "target_region" not in entry
    assert [f["id"] for f in stats["figures"]] == ["fig3_objective_history"]


def test_the_best_trials_run_is_shown_by_default(tmp_path):
    storage = f"sqlite:///{tmp_path / 's.db'}"
    study, _ = add_family_study(storage, "lattice-ei", "ei", seed=4, count=12)
    best = study.best_trial
    run_dir = write_run(tmp_path / "best-run", growth=0.5, images=False)
    study.add_trial(optuna.trial.create_trial(
        params=best.params, distributions=best.distributions, value=best.value + 1000,
        user_attrs={"seed": 77, "run_dir": str(run_dir)}))
    out = tmp_path / "r"
    assert runner.invoke(app, ["report", "--storage", storage, "--out", str(out)],
                         catch_exceptions=False).exit_code == 0
    (run,) = json.loads((out / "stats.json").read_text())["runs"]
    assert run["path"] == str(run_dir) and run["final_particles"] == round(1000 * np.exp(0.5))
