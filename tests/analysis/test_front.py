"""The report of a study of several objectives: its front, hypervolume and dominating designs."""

import numpy as np
import optuna
import pytest
from optuna.distributions import FloatDistribution, IntDistribution

from porofilm.analysis.front import front_data, single_objective_optimum
from porofilm.analysis.report import build_report
from porofilm.analysis.trace import load_study
from porofilm.fronts import dominates, hypervolume, non_dominated

DISTRIBUTIONS = {"n_unit": IntDistribution(1, 15), "d_bar": FloatDistribution(0.1, 0.9)}
# (n_unit, d_bar, n_bio, solid_fraction, n_bio >= 100 holds?)
TRIALS = [
    (4, 0.2, 50.0, 0.90, False),
    (5, 0.5, 400.0, 0.60, True),
    (6, 0.8, 300.0, 0.45, True),
    (7, 0.9, 120.0, 0.36, True),
    (8, 0.4, 350.0, 0.70, True),  # dominated by trial 1
    (9, 0.9, 90.0, 0.30, False),  # would be on the front, but violates the constraint
]


class Geometry:
    """A stand-in for porofilm.objective.FamilyGeometry: membrane solid fraction 1 - pi D^2 / 4."""

    def quantities(self, family, design):
        return {"solid_fraction": 1.0 - np.pi * design["d_bar"] ** 2 / 4}

    def slice(self, family, design):
        solid = np.zeros((8, 8), dtype=bool)
        solid[:, : int(8 * (1 - design["d_bar"]))] = True
        return solid, (0.0, 20.0, 0.0, 20.0), "z = 25 um"


@pytest.fixture
def storage(tmp_path):
    url = f"sqlite:///{tmp_path / 'studies.db'}"
    front = optuna.create_study(storage=url, study_name="pareto", directions=["maximize", "minimize"])
    front.set_user_attr("family", "membrane")
    front.set_user_attr("objectives", "n_bio:maximize,solid_fraction:minimize")
    for n, d, n_bio, solid, holds in TRIALS:
        front.add_trial(optuna.trial.create_trial(
            params={"n_unit": n, "d_bar": d}, distributions=DISTRIBUTIONS, values=[n_bio, solid],
            user_attrs={"n_bio": n_bio, "solid_fraction": solid},
            system_attrs={"constraints": [0.0 if holds else 10.0]}))
    single = optuna.create_study(storage=url, study_name="membrane-ei", direction="maximize")
    single.set_user_attr("family", "membrane")
    for n, d, n_bio in [(5, 0.6, 380.0), (6, 0.3, 100.0)]:  # optimum 380 at D 0.6: solid 0.717
        single.add_trial(optuna.trial.create_trial(params={"n_unit": n, "d_bar": d}, distributions=DISTRIBUTIONS,
                                                   value=n_bio))
    return url


def test_the_front_holds_the_feasible_non_dominated_trials_and_the_hypervolume_grows(storage):
    trace = load_study(storage, "pareto")
    assert trace.several and trace.objective_names == ("n_bio", "solid_fraction")
    assert list(trace.feasible) == [t[4] for t in TRIALS]
    data = front_data(trace)
    assert list(data.front) == [3, 2, 1]  # by n_bio: 120, 300, 400
    assert np.all(np.diff(data.hypervolume) >= 0)
    feasible = np.array([[t[2], t[3]] for t in TRIALS if t[4]])
    directions = ["maximize", "minimize"]
    assert data.hypervolume[-1] == pytest.approx(hypervolume(feasible, data.reference_point, directions))
    assert data.hypervolume[0] == 0.0  # the first trial violates the constraint
    # the sampler's rule: 10 % of the feasible front's range beyond its nadir
    on_front = feasible[non_dominated(feasible, directions)]
    span = on_front.max(axis=0) - on_front.min(axis=0)
    assert data.reference_point == pytest.approx([on_front[:, 0].min() - 0.1 * span[0], on_front[:, 1].max() + 0.1 * span[1]])


def test_a_reference_point_given_to_the_study_is_the_reports(storage):
    optuna.load_study(study_name="pareto", storage=storage).set_user_attr("reference_point", "10.0,1.0")
    data = front_data(load_study(storage, "pareto"))
    assert list(data.reference_point) == [10.0, 1.0]


def test_designs_dominating_the_single_objective_optimum(storage):
    single = load_study(storage, "membrane-ei")
    optimum = single_objective_optimum(single, ("n_bio", "solid_fraction"), Geometry())
    assert optimum.trial == 0 and optimum.values == pytest.approx([380.0, 1 - np.pi * 0.36 / 4])
    unknown = single_objective_optimum(single, ("n_bio", "solid_fraction"))
    assert np.isnan(unknown.values[1])  # no geometry and nothing recorded
    data = front_data(load_study(storage, "pareto"), optimum)
    assert list(data.dominating) == [1]  # 400 at 0.60 beats 380 at 0.717; 350 at 0.70 has less biofilm
    assert not dominates([350.0, 0.70], [380.0, 0.717], ["maximize", "minimize"])
    assert not dominates([400.0, 0.60], [380.0, np.nan], ["maximize", "minimize"])


def test_the_report_draws_the_front_with_its_designs(storage, tmp_path):
    traces = [load_study(storage, name) for name in ("pareto", "membrane-ei")]
    stats = build_report(traces, tmp_path / "report", geometry=Geometry())
    front = stats["fronts"]["pareto"]
    assert [row["trial"] for row in front["front"]] == [3, 2, 1]
    assert front["optimum"]["study"] == "membrane-ei" and front["optimum"]["n_bio"] == 380.0
    assert [row["trial"] for row in front["dominating_optimum"]] == [1]
    assert len(front["hypervolume"]) == len(TRIALS)
    ids = {f["id"] for f in stats["figures"]}
    assert {"fig9_front_pareto", "fig10_hypervolume_pareto"} <= ids
    assert "Designs that dominate the best design of membrane-ei" in (tmp_path / "report" / "index.html").read_text()
