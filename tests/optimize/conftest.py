"""Fixtures shared by the optimizer tests."""

import json
import os
import pathlib
import subprocess
import sys
import time

import pytest


def _dask_command(*args):
    dask = pathlib.Path(sys.executable).parent / "dask"
    return [str(dask), *args] if dask.exists() else [sys.executable, "-m", "dask", *args]


@pytest.fixture
def loopback_cluster(tmp_path):
    """A Dask scheduler and 2 one-thread workers on 127.0.0.1, as separate processes; yields a client."""
    distributed = pytest.importorskip("distributed")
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
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
