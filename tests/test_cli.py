"""The command line: bad input is refused with exit code 2 and nothing is written."""

import json
import subprocess
import sys

import pytest

BAD_SCENARIOS = {
    "unknown field": ("[box]\nlx_m = 5e-5\nwidth = 3\n", "box.width"),
    "negative radius": ("[cells]\ninitial_diameter_m = -1e-6\n", "cells.initial_diameter_m"),
    "box smaller than a cell": ("[box]\nlx_m = 1e-6\n", "box.lx_m"),
    "inoculum outside the box": (
        "[inoculum]\ncells = [[1e-5, 1e-5, 9e-5]]\n", "inoculum.cells[0][z]",
    ),
    "grid not cubic": ("[grid]\nshape = [30, 20, 30]\n", "grid.shape"),
    "bad nutrient mode": ("[nutrients]\nmode = \"fast\"\n", "nutrients.mode"),
}


def porofilm(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "porofilm.cli", *args], capture_output=True, text=True, cwd=cwd)


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_bad_scenario_exits_2_naming_the_field(tmp_path, case):
    text, field = BAD_SCENARIOS[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    result = porofilm("simulate", "--scenario", str(path), "--out", str(out))
    assert result.returncode == 2, result.stderr
    assert field in result.stderr
    assert "invalid" in result.stderr
    assert not out.exists()


def test_bad_design_exits_2_with_the_allowed_range(tmp_path):
    result = porofilm("simulate", "--family", "lattice", "--n-unit", "3", "--d-bar", "0.8", "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    assert "d_bar" in result.stderr and "0.1" in result.stderr and "0.5" in result.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("threads", ["0", "100000"])
def test_simulate_refuses_a_thread_count_beyond_the_cores(tmp_path, threads):
    result = porofilm("simulate", "--threads", threads, "--steps", "10", "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    assert "threads" in result.stderr and "1" in result.stderr
    assert not (tmp_path / "o").exists()


def test_simulate_writes_summary_and_resumes(tmp_path):
    scenario = tmp_path / "tiny.toml"
    scenario.write_text(
        'name = "tiny"\nsteps = 200\nseed = 3\n[box]\nlx_m = 1e-5\nly_m = 1e-5\nlz_m = 1e-5\n'
        "[regions]\ninitial_z_m = [0.0, 2e-6]\nmaterial_z_m = [2e-6, 6e-6]\nobjective_z_m = [6e-6, 1e-5]\n"
        "[inoculum]\ncount = 10\nregion_z_m = [0.0, 2e-6]\n[grid]\nshape = [2, 2, 2]\n"
        '[nutrients]\nmode = "uniform"\n[output]\ncheckpoint_every = 100\n'
    )
    out = tmp_path / "run"
    first = porofilm("simulate", "--scenario", str(scenario), "--out", str(out), "--threads", "1")
    assert first.returncode == 0, first.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 200 and summary["n_het"] + summary["n_eps"] >= 10
    assert summary["particle_steps"] >= 200 * 10
    again = porofilm("simulate", "--scenario", str(scenario), "--out", str(out))
    assert again.returncode == 2 and "--resume" in again.stderr
    longer = porofilm("simulate", "--resume", str(out), "--steps", "300")
    assert longer.returncode == 0, longer.stderr
    assert json.loads((out / "summary.json").read_text())["steps"] == 300
    rows = (out / "timeseries.csv").read_text().strip().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["0", "100", "200", "300"]


def test_custom_voxel_scaffold_from_the_command_line(tmp_path):
    import numpy as np

    solid = np.zeros((20, 20, 16), dtype=bool)
    solid[:, :, 6:10] = True  # a sealed slab between z = 3 and 5 um at 0.5 um voxels
    np.save(tmp_path / "slab.npy", solid)
    out = tmp_path / "run"
    result = porofilm("simulate", "--scenario", "quick", "--scaffold", str(tmp_path / "slab.npy"),
                      "--voxel-size", "5e-7", "--steps", "300", "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["family"] == "file" and summary["n_bio"] == 0
    bad = porofilm("simulate", "--scenario", "quick", "--scaffold", str(tmp_path / "slab.npy"),
                   "--voxel-size", "-1", "--out", str(tmp_path / "bad"))
    assert bad.returncode == 2 and "scaffold.voxel_size_m" in bad.stderr


def test_reproduce_refuses_a_budget_fraction_outside_its_range(tmp_path):
    result = porofilm("reproduce", "--budget-fraction", "1.5", "--out", str(tmp_path / "r"))
    assert result.returncode == 2 and "budget_fraction" in result.stderr
