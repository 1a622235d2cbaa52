"""`porofilm optimize --cluster slurm|pbs` against stand-in batch commands.

No scheduler runs here, so ``sbatch``/``qsub`` are replaced by small scripts on PATH that
start the submitted job script in the background (as a batch system would on a compute node)
and ``scancel``/``qdel`` by scripts that stop it. dask-jobqueue, its job script, the Dask
workers it starts and the study loop are the real ones.
"""

import os
import pathlib
import stat
import sys
import textwrap
import time

import optuna
import pytest
from optimize_app import optimize_app
from typer.testing import CliRunner

from porofilm.errors import ClusterStartError, InputError
from porofilm.commands.optimize import jobqueue_cluster
from porofilm.optimize.benchmark_problems import BenchmarkObjective

pytest.importorskip("dask_jobqueue")

SUBMIT = """\
#!/usr/bin/env bash
# stand-in for {submit}: run the job script in its own session, print a job id
spool={spool}
id=$$
script="${{@: -1}}"
cp "$script" "$spool/job-$id.sh"
setsid bash "$spool/job-$id.sh" > "$spool/job-$id.log" 2>&1 < /dev/null &
echo $! > "$spool/job-$id.pid"
echo "{answer}"
"""

CANCEL = """\
#!/usr/bin/env bash
# stand-in for {cancel}: stop each job's whole session
spool={spool}
for id in "$@"; do
  id=${{id%%.*}}
  pid=$(cat "$spool/job-$id.pid")
  kill -TERM -- "-$pid" 2>/dev/null || true
  echo "$id" >> "$spool/cancelled"
done
"""

BATCH = {
    "slurm": ("sbatch", "scancel", "Submitted batch job $id"),
    "pbs": ("qsub", "qdel", "$id.stand-in"),
}


def _stand_in_batch_system(tmp_path: pathlib.Path, kind: str) -> pathlib.Path:
    submit, cancel, answer = BATCH[kind]
    bin_dir = tmp_path / "bin"
    spool = tmp_path / "spool"
    bin_dir.mkdir()
    spool.mkdir()
    for name, text in ((submit, SUBMIT.format(submit=submit, spool=spool, answer=answer)),
                       (cancel, CANCEL.format(cancel=cancel, spool=spool))):
        path = bin_dir / name
        path.write_text(text)
        path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return spool


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.parametrize("kind", ["slurm", "pbs"])
def test_a_cluster_study_submits_jobs_runs_on_their_workers_and_cancels_them(tmp_path, monkeypatch, kind):
    spool = _stand_in_batch_system(tmp_path, kind)
    monkeypatch.setenv("PATH", f"{tmp_path / 'bin'}{os.pathsep}{os.environ['PATH']}")
    config = tmp_path / "cluster.toml"
    config.write_text(textwrap.dedent(f"""\
        [cluster]
        jobs = 2
        cores = 1
        memory = "2GB"
        walltime = "00:20:00"
        account = "biofilm-lab"
        python = "{sys.executable}"
        scheduler_options = {{ host = "127.0.0.1" }}
        worker_extra_args = ["--no-dashboard"]
        start_timeout_s = 120
        """))
    args = ["optimize", "--objective", "branin", "--budget", "6", "--n-init", "4", "--cluster", kind,
            "--cluster-config", str(config), "--out", str(tmp_path / "study"), "--quiet"]
    result = CliRunner().invoke(optimize_app(), args)
    assert result.exit_code == 0, result.output

    scripts = sorted(spool.glob("job-*.sh"))
    assert len(scripts) == 2
    text = scripts[0].read_text()
    if kind == "slurm":
        assert "#SBATCH --cpus-per-task=1" in text and "#SBATCH -t 00:20:00" in text
        assert "#SBATCH -A biofilm-lab" in text and "#SBATCH --mem=" in text
    else:
        assert "#PBS -l walltime=00:20:00" in text and "#PBS -A biofilm-lab" in text
        assert "ncpus=1" in text and "mem=" in text
    assert sys.executable in text and "distributed.cli.dask_worker" in text

    # both workers joined and evaluated trials: their logs show a connection to the scheduler
    logs = [p.read_text() for p in sorted(spool.glob("job-*.log"))]
    assert all("Registered to" in log for log in logs), logs

    study = optuna.load_study(study_name="branin-logei-seed0", storage=f"sqlite:///{tmp_path / 'study' / 'branin-logei-seed0.db'}")
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert len(complete) == 6
    f = BenchmarkObjective("branin")
    for trial in complete:
        assert trial.value == pytest.approx(f(trial.params, 0))

    # closing the study cancelled every job
    assert sorted((spool / "cancelled").read_text().split()) == sorted(p.stem.split("-")[1] for p in scripts)
    deadline = time.monotonic() + 30
    pids = [int(p.read_text()) for p in spool.glob("job-*.pid")]
    while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(_alive(pid) for pid in pids)


def test_a_cluster_whose_jobs_never_start_stops_after_its_start_timeout(tmp_path, monkeypatch):
    spool = _stand_in_batch_system(tmp_path, "slurm")
    (tmp_path / "bin" / "sbatch").write_text("#!/usr/bin/env bash\necho 'sbatch: error: invalid account' >&2\nexit 1\n")
    monkeypatch.setenv("PATH", f"{tmp_path / 'bin'}{os.pathsep}{os.environ['PATH']}")
    config = tmp_path / "cluster.toml"
    config.write_text('[cluster]\nstart_timeout_s = 3\nscheduler_options = { host = "127.0.0.1" }\n')
    args = ["optimize", "--objective", "branin", "--budget", "6", "--cluster", "slurm",
            "--cluster-config", str(config), "--out", str(tmp_path / "study"), "--quiet"]
    start = time.monotonic()
    result = CliRunner().invoke(optimize_app(), args)
    assert isinstance(result.exception, ClusterStartError), result.output
    assert "cluster.start_timeout_s = 3 s" in str(result.exception)
    assert time.monotonic() - start < 60
    assert not list(spool.glob("job-*.sh"))  # nothing was submitted
    assert not (tmp_path / "study" / "branin-logei-seed0.db").exists()  # and no study begun


def test_cluster_options_are_validated(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[cluster]\njobs = 0\n")
    with pytest.raises(InputError, match="cluster.jobs"):
        jobqueue_cluster("slurm", bad)
    slow = tmp_path / "slow.toml"
    slow.write_text("[cluster]\nstart_timeout_s = 0\n")
    with pytest.raises(InputError, match="cluster.start_timeout_s"):
        jobqueue_cluster("slurm", slow)
    broken = tmp_path / "broken.toml"
    broken.write_text("[cluster\n")
    with pytest.raises(InputError, match="cluster_config"):
        jobqueue_cluster("slurm", broken)
    with pytest.raises(InputError, match="cluster"):
        jobqueue_cluster("lsf", None)


@pytest.mark.parametrize("kind, command", [("slurm", "sbatch"), ("pbs", "qsub")])
def test_a_cluster_without_its_batch_commands_is_refused(tmp_path, monkeypatch, kind, command):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(InputError, match=command):
        jobqueue_cluster(kind, None)
