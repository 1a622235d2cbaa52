"""Run directories: a finished run is reused, another scenario's run is never mistaken for it."""

import pytest

from porofilm.errors import InputError
from porofilm.objective import family_objective
from porofilm.run_directory import run_scenario, with_overrides
from porofilm.scenario import BoxSpec, GridSpec, InoculumSpec, RegionsSpec, Scenario, load_scenario


def tiny(seed=3, name="tiny"):
    from porofilm.nutrients import NutrientParams

    return Scenario(
        name=name, steps=200, seed=seed, box=BoxSpec(10e-6, 10e-6, 10e-6), grid=GridSpec((2, 2, 2)),
        regions=RegionsSpec((0.0, 2e-6), (2e-6, 6e-6), (6e-6, 10e-6)),
        inoculum=InoculumSpec(count=10, region_z_m=(0.0, 2e-6)), nutrients=NutrientParams(mode="uniform"),
    )


def test_finished_run_is_read_back_and_a_foreign_one_refused(tmp_path):
    first = run_scenario(tiny(), tmp_path / "run")
    stamp = (tmp_path / "run" / "summary.json").stat().st_mtime_ns
    again = run_scenario(tiny(), tmp_path / "run")
    assert again.n_het == first.n_het and again.n_eps == first.n_eps
    assert (tmp_path / "run" / "summary.json").stat().st_mtime_ns == stamp
    with pytest.raises(InputError, match="holds a run of scenario 'tiny' seed 3"):
        run_scenario(tiny(seed=4), tmp_path / "run")
    with pytest.raises(InputError, match="not 'other'"):
        run_scenario(tiny(name="other"), tmp_path / "run")


def test_family_runs_of_different_base_scenarios_get_different_folders(tmp_path):
    params = {"n_unit": 4, "d_bar": 0.5}
    paper = family_objective("membrane", steps=10, out_root=tmp_path)
    quick = family_objective("membrane", steps=10, out_root=tmp_path, scenario="quick")
    assert paper.run_dir(params, 1) != quick.run_dir(params, 1)
    assert quick.run_dir(params, 1).name.startswith("quick-membrane_n04")
    assert with_overrides(load_scenario("quick"), family="membrane", n_unit=4, d_bar=0.5).name == "quick"
    assert with_overrides(load_scenario("unconfined"), family="lattice", n_unit=4, d_bar=0.3).name == "lattice"
