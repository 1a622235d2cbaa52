import json
import os
import pathlib
import socket
import subprocess
import sys
import time

import pytest
from objectives import NumbaThreads, SlowBranin
from optuna.trial import TrialState

from porofilm.optimize import optimize
from porofilm.optimize.executors import DaskExecutor, ProcessExecutor
from porofilm.optimize.test_functions import objective_space

distributed = pytest.importorskip("distributed")


def _dask_command(*args):
    dask = pathlib.Path(sys.executable).parent / "dask"
    return [str(dask), *args] if dask.exists() else [sys.executable, "-m", "dask", *args]


@pytest.fixture
def loopback_cluster(tmp_path):
    scheduler_file = tmp_path / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    processes = [
        subprocess.Popen(
            _dask_command("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(scheduler_file)),
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    deadline = time.monotonic() + 60
    while not scheduler_file.exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    for _ in range(2):
        processes.append(
            subprocess.Popen(
                _dask_command("worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1", "--no-nanny", "--no-dashboard"),
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
    address = json.loads(scheduler_file.read_text())["address"]
    client = distributed.Client(address, timeout=60)
    client.wait_for_workers(2, timeout=90)
    yield client
    client.close()
    for process in reversed(processes):
        process.terminate()
    for process in processes:
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()


def test_study_on_a_loopback_dask_cluster_equals_the_local_run(loopback_cluster):
    client = loopback_cluster
    worker_addresses = set(client.scheduler_info()["workers"])
    space = objective_space("branin-mi")
    kwargs = dict(seed=7, direction="minimize", noisy=False, n_init=4)
    on_dask = optimize(SlowBranin(0.05), space, 10, executor=DaskExecutor(client), **kwargs)
    local = optimize(SlowBranin(), space, 10, executor=ProcessExecutor(2), **kwargs)
    assert all(t.state == TrialState.COMPLETE for t in on_dask.trials)
    used = {t.user_attrs["worker"] for t in on_dask.trials}
    assert used <= worker_addresses and len(used) == 2
    assert all(t.user_attrs["host"] == socket.gethostname() for t in on_dask.trials)
    for a, b in zip(on_dask.trials, local.trials, strict=True):
        assert (a.number, a.params, a.value, a.user_attrs["seed"]) == (b.number, b.params, b.value, b.user_attrs["seed"])
    # each evaluation's numba kernels run on one thread unless asked otherwise
    executor = DaskExecutor(client)
    executor.submit(0, NumbaThreads(), {"n_unit": 1, "d_bar": 0.0}, 0)
    outcomes = []
    while not outcomes:
        outcomes = executor.poll(timeout=30)
    assert outcomes[0][1].value == 1.0
