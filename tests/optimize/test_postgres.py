"""A study stored on a real PostgreSQL server, evaluated on a loopback Dask cluster, killed and resumed.

The server is a throwaway one: ``initdb`` in a temporary folder, listening on 127.0.0.1 only,
stopped at the end. It runs as an unprivileged user when the tests run as root (PostgreSQL
refuses to run as root). The test skips where PostgreSQL's programs or psycopg2 are absent.
"""

import glob
import os
import pwd
import shutil
import socket
import subprocess
import sys
import tempfile
import textwrap

import optuna
import pytest
from objectives import SlowBranin
from interrupt import kill_mid_study
from optuna.trial import TrialState

from porofilm.optimize import optimize
from porofilm.optimize.executors import ProcessExecutor
from porofilm.optimize.benchmark_problems import objective_space

pytest.importorskip("distributed")
pytest.importorskip("psycopg2", reason="psycopg2 (PostgreSQL's Python driver) is not installed")

BUDGET = 8


def _postgres_bin() -> str | None:
    """The folder holding initdb and pg_ctl: on PATH, else Debian's /usr/lib/postgresql/N/bin."""
    initdb = shutil.which("initdb")
    if initdb:
        return os.path.dirname(initdb)
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(p.split("/")[-3]))
    return os.path.dirname(found[-1]) if found else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def postgres_url():
    """A PostgreSQL server on 127.0.0.1 for this test; yields the URL of its ``postgres`` database."""
    bindir = _postgres_bin()
    if bindir is None:
        pytest.skip("PostgreSQL is not installed (no initdb on PATH or under /usr/lib/postgresql)")
    run_as = {}
    if os.geteuid() == 0:
        account = next((name for name in ("postgres", "nobody") if _has_user(name)), None)
        if account is None:
            pytest.skip("running as root and no unprivileged user (postgres, nobody) to run PostgreSQL as")
        entry = pwd.getpwnam(account)
        run_as = {"user": entry.pw_uid, "group": entry.pw_gid}
    base = tempfile.mkdtemp(prefix="porofilm-pg-")
    data, sockets, log = os.path.join(base, "data"), os.path.join(base, "sockets"), os.path.join(base, "server.log")
    os.mkdir(sockets)
    if run_as:
        for path in (base, sockets):
            os.chown(path, run_as["user"], run_as["group"])
    port = _free_port()
    env = dict(os.environ, LC_ALL="C")
    subprocess.run(
        [os.path.join(bindir, "initdb"), "-D", data, "-U", "porofilm", "--auth=trust", "-E", "UTF8", "--no-sync"],
        check=True, stdout=subprocess.DEVNULL, env=env, cwd=base, **run_as,
    )
    options = f"-c listen_addresses=127.0.0.1 -c port={port} -c unix_socket_directories={sockets} -c fsync=off"
    pg_ctl = os.path.join(bindir, "pg_ctl")
    subprocess.run(
        [pg_ctl, "-D", data, "-l", log, "-o", options, "-w", "-t", "60", "start"],
        check=True, stdout=subprocess.DEVNULL, env=env, cwd=base, **run_as,
    )
    try:
        yield f"postgresql+psycopg2://porofilm@127.0.0.1:{port}/postgres"
    finally:
        subprocess.run([pg_ctl, "-D", data, "-m", "fast", "-w", "stop"], stdout=subprocess.DEVNULL, env=env, cwd=base, **run_as)
        shutil.rmtree(base, ignore_errors=True)


def _has_user(name: str) -> bool:
    try:
        pwd.getpwnam(name)
    except KeyError:
        return False
    return True


_SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from distributed import Client
    from objectives import SlowBranin
    from porofilm.optimize import optimize
    from porofilm.optimize.executors import DaskExecutor
    from porofilm.optimize.benchmark_problems import objective_space

    if __name__ == "__main__":
        executor = DaskExecutor(Client(sys.argv[3], timeout=60), owns_client=True)
        optimize(SlowBranin(float(sys.argv[1])), objective_space("branin-mi"), {budget}, seed=13, storage=sys.argv[2],
                 direction="minimize", noisy=False, n_init=4, study_name="pg", executor=executor)
    """
)


def _summary(trials):
    return [(t.number, t.state, t.params, t.value, t.user_attrs.get("seed"), t.user_attrs.get("phase")) for t in trials]


def test_postgres_study_on_dask_killed_and_resumed_equals_an_uninterrupted_sqlite_run(
    postgres_url, loopback_cluster, tmp_path
):
    script = tmp_path / "run_study.py"
    script.write_text(_SCRIPT.format(tests=os.path.dirname(__file__), budget=BUDGET))
    address = loopback_cluster.scheduler.address
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    storage = optuna.storages.RDBStorage(postgres_url)  # the tables exist before the optimizer starts
    process = subprocess.Popen([sys.executable, str(script), "0.3", postgres_url, address], env=env)
    killed_with = kill_mid_study(process, "pg", storage, 4)
    assert killed_with is not None, "the study should have been killed mid-way"
    before = {t.number: t for t in optuna.load_study(study_name="pg", storage=storage).get_trials()}
    assert len(before) < BUDGET and any(t.state == TrialState.RUNNING for t in before.values())

    subprocess.run([sys.executable, str(script), "0.0", postgres_url, address], env=env, check=True, timeout=180)
    after = optuna.load_study(study_name="pg", storage=storage).get_trials()
    assert [t.number for t in after] == list(range(BUDGET))
    assert all(t.state == TrialState.COMPLETE for t in after)
    workers = set(loopback_cluster.scheduler_info()["workers"])
    assert {t.user_attrs["worker"] for t in after} <= workers
    for number, old in before.items():
        if old.state == TrialState.COMPLETE:  # kept, not evaluated again
            assert after[number].datetime_complete == old.datetime_complete

    reference = optimize(
        SlowBranin(),
        objective_space("branin-mi"),
        BUDGET,
        seed=13,
        storage=f"sqlite:///{tmp_path / 'reference.db'}",
        study_name="pg",
        direction="minimize",
        noisy=False,
        n_init=4,
        executor=ProcessExecutor(2),
    )
    assert _summary(after) == _summary(reference.trials)
