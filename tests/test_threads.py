"""Thread settings: chosen from the work, kept on resume, divided among evaluations, and no
spinning OpenMP threads."""

import subprocess
import sys

import numba
import pytest

from porofilm import cpu
from porofilm.cpu import PARTICLES_PER_THREAD, KernelThreads, automatic_threads


def test_small_systems_run_on_one_thread_and_large_ones_on_more():
    assert automatic_threads(0, 8) == 1
    assert automatic_threads(PARTICLES_PER_THREAD - 1, 8) == 1
    assert automatic_threads(2 * PARTICLES_PER_THREAD, 8) == 2
    assert automatic_threads(100 * PARTICLES_PER_THREAD, 8) == 8
    assert automatic_threads(100 * PARTICLES_PER_THREAD, 1) == 1


@pytest.mark.skipif(cpu.usable_threads() < 2, reason="needs two usable threads")
def test_a_run_sets_its_threads_while_it_advances_and_restores_them():
    before = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        with KernelThreads(None) as threads:
            assert threads.adapt(1000) == 1 and numba.get_num_threads() == 1
            assert threads.adapt(3 * PARTICLES_PER_THREAD) == 2 and numba.get_num_threads() == 2
        assert numba.get_num_threads() == 2
        with KernelThreads(1) as threads:
            assert threads.adapt(10 * PARTICLES_PER_THREAD) == 1
        assert numba.get_num_threads() == 2
    finally:
        numba.set_num_threads(before)


def test_a_simulation_records_its_thread_setting(tmp_path):
    import h5py

    from porofilm.run_directory import prepare, with_overrides
    from porofilm.scenario import load_scenario
    from porofilm.sim.simulation import Simulation

    scenario = with_overrides(load_scenario("quick"), steps=2)
    prepare(scenario, tmp_path / "auto").run()
    prepare(scenario, tmp_path / "one", threads=1).run()
    with h5py.File(tmp_path / "auto" / "checkpoint.h5") as handle:
        assert handle.attrs["threads"] == 0
    with h5py.File(tmp_path / "one" / "checkpoint.h5") as handle:
        assert handle.attrs["threads"] == 1
    assert Simulation.resume(tmp_path / "one").threads == 1
    assert Simulation.resume(tmp_path / "auto").threads is None
    assert Simulation.resume(tmp_path / "auto", threads=1).threads == 1


def test_demo_and_reproduce_run_two_evaluations_on_any_machine(monkeypatch, tmp_path):
    from porofilm import reproduce

    seen = {}

    def fake_studies(plan, out, storage, workers, dask_scheduler, seed, say, threads=None):
        seen.update(workers=workers, threads=threads)
        raise KeyboardInterrupt

    monkeypatch.setattr(reproduce, "run_studies", fake_studies)
    for run in (lambda: reproduce.demo(tmp_path / "d"), lambda: reproduce.reproduce("quick", tmp_path / "r")):
        with pytest.raises(KeyboardInterrupt):
            run()
        assert seen == {"workers": reproduce.DEFAULT_WORKERS, "threads": None}
    with pytest.raises(KeyboardInterrupt):
        reproduce.demo(tmp_path / "d", workers=1, threads=1)
    assert seen == {"workers": 1, "threads": 1}


def test_workers_divide_the_cores():
    from porofilm.optimize.executors import ProcessExecutor

    cores = cpu.usable_threads()
    assert ProcessExecutor(2).threads_per_worker == max(1, cores // 2)
    assert ProcessExecutor(1).threads_per_worker == cores
    assert ProcessExecutor(2, threads_per_worker=1).threads_per_worker == 1


def test_importing_porofilm_makes_waiting_openmp_threads_sleep():
    code = "import os; os.environ.pop('OMP_WAIT_POLICY', None); import porofilm; print(os.environ['OMP_WAIT_POLICY'])"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.strip() == "PASSIVE", result.stderr
    chosen = subprocess.run([sys.executable, "-c", "import os, porofilm; print(os.environ['OMP_WAIT_POLICY'])"],
                            capture_output=True, text=True, env={**__import__("os").environ, "OMP_WAIT_POLICY": "ACTIVE"})
    assert chosen.stdout.strip() == "ACTIVE"
