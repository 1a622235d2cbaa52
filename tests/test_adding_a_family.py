"""Adding a scaffold family takes one file and one registration (square_holes.py): the
simulator, a study and its report then take it like the paper's families."""

import json

import optuna
from cli_run import run_cli
from square_holes import FAMILY, SCENARIO, SquareHoles

from porofilm.analysis.design_space import family_bounds
from porofilm.families import family, family_names
from porofilm.optimize import family_space
from porofilm.scenario import load_scenario
from porofilm.sim.simulation import Simulation


def test_the_registry_entry_is_what_every_layer_reads():
    assert "square-holes" in family_names() and family("square-holes") is FAMILY
    space = family_space("square-holes")
    assert [(p.name, p.low, p.high) for p in space.params] == [("n_unit", 1, 4), ("d_bar", 0.2, 0.8)]
    bounds = family_bounds("square-holes")
    assert (bounds.n_min, bounds.n_max, bounds.d_min, bounds.d_max) == (1, 4, 0.2, 0.8)
    simulation = Simulation(load_scenario(SCENARIO))
    assert isinstance(simulation.scaffold, SquareHoles) and simulation.scaffold.n_unit == 2


def test_simulate_optimize_and_report_take_a_registered_family(tmp_path, monkeypatch, capsys):
    run = tmp_path / "run"
    code, captured = run_cli(monkeypatch, capsys, "simulate", "--scenario", SCENARIO, "--family", "square-holes",
                             "--n-unit", "4", "--d-bar", "0.6", "--out", run)
    assert code == 0, captured.err
    summary = json.loads((run / "summary.json").read_text())
    assert summary["family"] == "square-holes" and (summary["n_unit"], summary["d_bar"]) == (4, 0.6)
    code, captured = run_cli(monkeypatch, capsys, "simulate", "--scenario", SCENARIO, "--family", "square-holes",
                           "--n-unit", "4", "--d-bar", "0.9", "--out", tmp_path / "refused")
    assert code == 2 and "d_bar" in captured.err and "[0.2, 0.8]" in captured.err

    studies = tmp_path / "studies"
    code, captured = run_cli(monkeypatch, capsys, "optimize", "--family", "square-holes", "--budget", "3",
                           "--n-init", "2", "--workers", "1", "--quiet", "--out", studies)
    assert code == 0, captured.err
    storage = f"sqlite:///{studies / 'square-holes-lognei-seed0.db'}"
    study = optuna.load_study(study_name="square-holes-lognei-seed0", storage=storage)
    trials = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(trials) == 3
    assert all(1 <= t.params["n_unit"] <= 4 and 0.2 <= t.params["d_bar"] <= 0.8 for t in trials)

    report = tmp_path / "report"
    code, captured = run_cli(monkeypatch, capsys, "report", "--storage", storage, "--out", report)
    assert code == 0, captured.err
    stats = json.loads((report / "stats.json").read_text())
    assert "square-holes-lognei-seed0" in json.dumps(stats["studies"])
    assert (report / "index.html").is_file()
