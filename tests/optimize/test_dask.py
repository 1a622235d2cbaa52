import socket

import pytest
from objectives import NumbaThreads, SlowBranin
from optuna.trial import TrialState

from porofilm.optimize import optimize
from porofilm.optimize.executors import DaskExecutor, ProcessExecutor
from porofilm.optimize.benchmark_problems import objective_space

distributed = pytest.importorskip("distributed")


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


def test_a_study_of_two_objectives_on_dask_equals_the_local_run(loopback_cluster):
    from objectives import SlowBraninCurrin

    kwargs = dict(seed=3, objectives={"branin": "minimize", "currin": "minimize"}, noisy=False, n_init=4)
    space = objective_space("branin-currin")
    on_dask = optimize(SlowBraninCurrin(0.05), space, 7, executor=DaskExecutor(loopback_cluster), **kwargs)
    local = optimize(SlowBraninCurrin(), space, 7, executor=ProcessExecutor(2), **kwargs)
    assert [(t.number, t.params, t.values) for t in on_dask.trials] == [(t.number, t.params, t.values) for t in local.trials]
    assert all(t.user_attrs["currin"] == t.values[1] for t in on_dask.trials)
