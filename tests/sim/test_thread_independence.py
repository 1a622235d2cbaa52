"""A run's particles do not depend on the number of threads that computed them: the same
scenario and seed on 1 and 2 threads, and resumed on the other count, agree bit for bit."""

import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

from porofilm.sim.kernels.forces import MIN_BLOCK_ROWS

# enough particles for three force blocks; cells born just below the division size, so that
# every biology step divides and extracts
SCENARIO = f"""
name = "threads"
steps = 60
seed = 5
[box]
lx_m = 40e-6
ly_m = 40e-6
lz_m = 20e-6
[regions]
initial_z_m = [0.0, 8e-6]
material_z_m = [8e-6, 14e-6]
objective_z_m = [14e-6, 20e-6]
[cells]
initial_diameter_m = 1.358e-6
[inoculum]
count = {3 * MIN_BLOCK_ROWS + 500}
region_z_m = [0.0, 10e-6]
[integration]
biology_every = 20
[grid]
shape = [8, 8, 4]
[nutrients]
mode = "uniform"
bulk_substrate_kg_m3 = 3e-5
initial_substrate_kg_m3 = 3e-5
[output]
profile_every = 0
snapshot_every = 0
checkpoint_every = 20
"""


def simulate(*args, threads_env):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads_env))
    result = subprocess.run([sys.executable, "-m", "porofilm", "simulate", *map(str, args)],
                            capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    return result


def particles(run_dir):
    with h5py.File(run_dir / "checkpoint.h5", "r") as handle:
        return int(handle.attrs["step"]), int(handle.attrs["threads"]), {
            name: handle["particles"][name][()] for name in handle["particles"]}


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores to run two threads")
def test_one_and_two_threads_and_a_resume_across_them_give_the_same_particles(tmp_path):
    scenario = tmp_path / "threads.toml"
    scenario.write_text(SCENARIO)
    simulate("--scenario", scenario, "--threads", 1, "--out", tmp_path / "one", threads_env=2)
    simulate("--scenario", scenario, "--threads", 2, "--out", tmp_path / "two", threads_env=2)
    # 2 threads to step 40, then resumed: once on its recorded 2 threads, once told 1 thread
    simulate("--scenario", scenario, "--threads", 2, "--steps", 40, "--out", tmp_path / "half", threads_env=2)
    for name in ("kept", "switched"):
        target = tmp_path / name
        target.mkdir()
        for item in ("checkpoint.h5", "timeseries.csv", "zprofile.csv", "summary.json"):
            if (tmp_path / "half" / item).exists():
                (target / item).write_bytes((tmp_path / "half" / item).read_bytes())
        (target / "snapshots").mkdir()
    assert particles(tmp_path / "kept")[:2] == (40, 2)
    simulate("--resume", tmp_path / "kept", "--steps", 60, threads_env=2)
    simulate("--resume", tmp_path / "switched", "--steps", 60, "--threads", 1, threads_env=2)

    step, threads, reference = particles(tmp_path / "one")
    assert (step, threads) == (60, 1)
    assert len(reference["positions"]) > 3 * MIN_BLOCK_ROWS + 500  # cells divided
    for name, recorded in (("two", 2), ("kept", 2), ("switched", 1)):
        step, threads, other = particles(tmp_path / name)
        assert (step, threads) == (60, recorded), name
        assert sorted(other) == sorted(reference)
        for array in reference:
            assert other[array].dtype == reference[array].dtype
            assert np.array_equal(other[array].view(np.uint8), reference[array].view(np.uint8)), (name, array)
    summaries = [json.loads((tmp_path / n / "summary.json").read_text()) for n in ("one", "two", "kept", "switched")]
    assert len({(s["n_het"], s["n_eps"], s["n_bio"]) for s in summaries}) == 1
