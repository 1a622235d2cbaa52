"""Bad input on every verb: exit code 2, a message naming the input and what is allowed, no
traceback and nothing written."""

import subprocess
import sys

import cli_run
import pytest

from porofilm import cli


def run_cli(monkeypatch, capsys, *args):
    """(exit code, stderr) of ``porofilm ARGS`` run in this process."""
    code, captured = cli_run.run_cli(monkeypatch, capsys, *args)
    return code, captured.err


@pytest.fixture
def files(tmp_path):
    (tmp_path / "afile").write_text("hi\n")
    (tmp_path / "binary.toml").write_bytes(b"\x00\x01\xff\xfe")
    (tmp_path / "latin1.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    (tmp_path / "empty.toml").write_text("")
    (tmp_path / "text.tif").write_text("not a tiff\n")
    (tmp_path / "text.npy").write_text("not an array\n")
    (tmp_path / "binary.csv").write_bytes(b"\x00\x01\xff\xfe\x00")
    (tmp_path / "open.stl").write_text(
        "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1e-5 0 0\nvertex 0 1e-5 0\n"
        "endloop\nendfacet\nendsolid x\n"
    )
    return tmp_path


def listing(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


CASES = {
    "simulate --out file": (["simulate", "--out", "{d}/afile", "--steps", "5"], "out", "existing file"),
    "optimize --out file": (["optimize", "--objective", "branin", "--budget", "2", "--out", "{d}/afile"], "out", "existing file"),
    "report --out file": (["report", "--out", "{d}/afile", "--trace", "{d}/binary.csv", "--family", "membrane"], "out", "existing file"),
    "text .tif scaffold": (["simulate", "--scenario", "quick", "--scaffold", "{d}/text.tif", "--out", "{d}/o"], "scaffold.file", "TIFF"),
    "text .npy scaffold": (["simulate", "--scenario", "quick", "--scaffold", "{d}/text.npy", "--out", "{d}/o"], "scaffold.file", ".npy"),
    "binary scenario": (["simulate", "--scenario", "{d}/binary.toml", "--out", "{d}/o"], "scenario", "UTF-8"),
    "latin-1 scenario": (["simulate", "--scenario", "{d}/latin1.toml", "--out", "{d}/o"], "scenario", "UTF-8"),
    "binary trace": (["report", "--trace", "{d}/binary.csv", "--family", "membrane", "--out", "{d}/o"], "trace", "UTF-8"),
    "optimize garbage storage": (["optimize", "--objective", "branin", "--budget", "2", "--storage", "garbage://x", "--out", "{d}/o"], "storage", "sqlite:///"),
    "optimize storage not a url": (["optimize", "--objective", "branin", "--budget", "2", "--storage", "not-a-url", "--out", "{d}/o"], "storage", "sqlite:///"),
    "optimize sqlite in a missing folder": (["optimize", "--objective", "branin", "--budget", "2", "--storage", "sqlite:///{d}/none/x.db", "--out", "{d}/o"], "storage", "existing folder"),
    "characterize garbage storage": (["characterize", "--family", "membrane", "--sweep", "d_bar=0.1,0.2", "--fix", "n_unit=3", "--storage", "garbage://x", "--out-root", "{d}/o"], "storage", "sqlite:///"),
    "characterize sqlite in a missing folder": (["characterize", "--family", "membrane", "--sweep", "d_bar=0.1,0.2", "--fix", "n_unit=3", "--storage", "sqlite:///{d}/none/x.db", "--out-root", "{d}/o"], "storage", "existing folder"),
    "report garbage storage": (["report", "--storage", "garbage://x", "--out", "{d}/o"], "storage", "sqlite:///"),
    "report missing database": (["report", "--storage", "sqlite:///{d}/missing.db", "--out", "{d}/o"], "storage", "existing"),
    "report sqlite in a missing folder": (["report", "--storage", "sqlite:///{d}/none/x.db", "--out", "{d}/o"], "storage", "existing"),
    "report on a file that is no database": (["report", "--storage", "sqlite:///{d}/afile", "--out", "{d}/o"], "storage", "could not be opened"),
    "storage of an unknown driver": (["report", "--storage", "postgresql+nosuchdriver://u@h/db", "--out", "{d}/o"], "storage", "sqlite:///"),
    # psycopg missing here ("needs a database driver"); where installed, no server at h answers
    "postgresql without a driver or server": (["report", "--storage", "postgresql://u@h.invalid/db", "--out", "{d}/o"], "storage", "is invalid"),
    "malformed scheduler": (["optimize", "--objective", "branin", "--budget", "2", "--dask-scheduler", "garbage", "--out", "{d}/o"], "dask_scheduler", "tcp://HOST:PORT"),
    "scheduler without port": (["optimize", "--objective", "branin", "--budget", "2", "--dask-scheduler", "tcp://localhost", "--out", "{d}/o"], "dask_scheduler", "tcp://HOST:PORT"),
    "reproduce malformed scheduler": (["reproduce", "--dask-scheduler", "tcp://:99999", "--out", "{d}/o"], "dask_scheduler", "tcp://HOST:PORT"),
    "simulate --steps 0": (["simulate", "--steps", "0", "--out", "{d}/o"], "steps", "[1,"),
    "report --zprofile-step -5": (["report", "--zprofile-step", "-5", "--trace", "{d}/binary.csv", "--family", "membrane", "--out", "{d}/o"], "zprofile_step", "[0,"),
    "empty scenario": (["simulate", "--scenario", "{d}/empty.toml", "--out", "{d}/o"], "scenario", "quick"),
    "inoculum that cannot fit": (["simulate", "--scenario", "quick", "--inoculum", "100000", "--out", "{d}/o"], "inoculum.count", "<= "),
    "open STL": (["simulate", "--scenario", "quick", "--scaffold", "{d}/open.stl", "--out", "{d}/o"], "scaffold.file", "closed"),
    "--d-bar without --family": (["simulate", "--d-bar", "0.3", "--out", "{d}/o"], "family", "--d-bar"),
    "--n-unit without --family": (["simulate", "--n-unit", "3", "--out", "{d}/o"], "family", "--n-unit"),
    "--family with --scaffold": (["simulate", "--family", "membrane", "--n-unit", "3", "--d-bar", "0.3", "--scaffold", "{d}/open.stl", "--out", "{d}/o"], "family", "--scaffold"),
    "simulate --out ''": (["simulate", "--out", "", "--steps", "2"], "out", "directory"),
    "optimize --out ''": (["optimize", "--objective", "branin", "--budget", "2", "--out", ""], "out", "directory"),
    "report --out ''": (["report", "--out", "", "--trace", "{d}/binary.csv", "--family", "membrane"], "out", "directory"),
    "demo --out ''": (["demo", "--out", ""], "out", "directory"),
    "characterize --out-root file": (["characterize", "--family", "membrane", "--sweep", "d_bar=0.1,0.2", "--fix", "n_unit=3", "--storage", "sqlite:///{d}/s.db", "--out-root", "{d}/afile"], "out_root", "existing file"),
    "reproduce --out file": (["reproduce", "--out", "{d}/afile"], "out", "existing file"),
    "demo --threads 0": (["demo", "--threads", "0", "--out", "{d}/o"], "threads", "[1,"),
    "optimize --threads 0": (["optimize", "--family", "membrane", "--threads", "0", "--out", "{d}/o"], "threads", "[1,"),
    "optimize unknown objective": (["optimize", "--family", "membrane", "--objectives", "n_bio,volume", "--out", "{d}/o"],
                                   "objectives", "n_bio, n_het, n_eps, solid_fraction,"),
    "optimize one objective": (["optimize", "--family", "membrane", "--objectives", "n_bio", "--out", "{d}/o"],
                               "objectives", "two or more of n_bio,"),
    "optimize unknown direction": (["optimize", "--family", "membrane", "--objectives", "up:n_bio,solid_fraction",
                                    "--out", "{d}/o"], "objectives", "max: or min:"),
    "optimize malformed constraint": (["optimize", "--family", "membrane", "--objectives", "n_bio,solid_fraction",
                                       "--constraint", "min_feature_m = 1e-6", "--out", "{d}/o"],
                                      "constraint", "NAME OP NUMBER"),
    "optimize constraint on an unknown quantity": (["optimize", "--family", "membrane", "--constraint", "volume <= 1",
                                                    "--out", "{d}/o"], "constraint", "min_feature_m"),
    "optimize objectives of a one-objective benchmark": (["optimize", "--objective", "branin", "--objectives",
                                                          "branin,currin", "--out", "{d}/o"], "objectives", "branin-currin"),
    "optimize reference point per objective": (["optimize", "--objective", "branin-currin", "--objectives",
                                                "branin,currin", "--reference-point", "1", "--out", "{d}/o"],
                                               "reference_point", "2 finite numbers"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_exits_2_naming_it_and_writes_nothing(monkeypatch, capsys, files, case):
    args, field, allowed = CASES[case]
    monkeypatch.chdir(files)
    before = listing(files)
    code, err = run_cli(monkeypatch, capsys, *[a.replace("{d}", str(files)) for a in args])
    assert code == 2, err
    assert f"{field} = " in err and allowed in err, err
    assert "Traceback" not in err
    assert listing(files) == before


@pytest.mark.parametrize("content", [b"", b"\x89HDF\r\n\x1a\n" + b"\x00" * 40], ids=["empty", "truncated"])
def test_resume_from_a_damaged_checkpoint_is_refused_and_leaves_the_files(monkeypatch, capsys, tmp_path, content):
    run = tmp_path / "run"
    run.mkdir()
    (run / "checkpoint.h5").write_bytes(content)
    (run / "timeseries.csv").write_text("step\n0\n")
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    code, err = run_cli(monkeypatch, capsys, "simulate", "--resume", run)
    assert code == 2, err
    assert "checkpoint" in err and "damaged" in err
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before


def test_a_checkpoint_cut_short_is_damaged(monkeypatch, capsys, tmp_path):
    from porofilm.run_directory import prepare, with_overrides
    from porofilm.scenario import load_scenario

    scenario = with_overrides(load_scenario("quick"), steps=1)
    simulation = prepare(scenario, tmp_path / "run")
    simulation.run()
    path = tmp_path / "run" / "checkpoint.h5"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    code, err = run_cli(monkeypatch, capsys, "simulate", "--resume", tmp_path / "run")
    assert code == 2 and "damaged" in err, err
    assert path.read_bytes() == data[: len(data) // 2]


def test_an_unreachable_scheduler_is_a_clear_exit_1(monkeypatch, capsys, tmp_path):
    from porofilm.errors import SchedulerUnreachableError
    from porofilm.optimize.executors import DaskExecutor

    with pytest.raises(SchedulerUnreachableError, match="no Dask scheduler answered at tcp://127.0.0.1:9"):
        DaskExecutor.connect("tcp://127.0.0.1:9", timeout_s=1.0)

    def refuse(*args, **kwargs):
        raise SchedulerUnreachableError("no Dask scheduler answered at tcp://127.0.0.1:9 within 1 s")

    monkeypatch.setattr(DaskExecutor, "connect", classmethod(lambda cls, *a, **k: refuse()))
    code, err = run_cli(monkeypatch, capsys, "optimize", "--objective", "branin", "--budget", "2",
                        "--dask-scheduler", "tcp://127.0.0.1:9", "--out", tmp_path / "o")
    assert code == 1 and "no Dask scheduler answered" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_failed_optimize_leaves_no_empty_out_folder(monkeypatch, capsys, tmp_path):
    out = tmp_path / "new" / "studies"
    code, err = run_cli(monkeypatch, capsys, "optimize", "--family", "membrane", "--scenario",
                        tmp_path / "missing.toml", "--out", out)
    assert code == 2 and "scenario" in err
    assert not (tmp_path / "new").exists()


def test_input_errors_come_before_any_progress_bar(monkeypatch, capsys, tmp_path):
    from porofilm.optimize.study import optimize
    from porofilm.optimize.benchmark_problems import objective_space

    # a study of seed 1; asking for it with seed 0 is refused once the storage is open
    optimize(lambda params, seed: 0.0, objective_space("branin"), 1, storage=f"sqlite:///{tmp_path / 's.db'}",
             study_name="s", direction="minimize", noisy=False, seed=1)
    code, err = run_cli(monkeypatch, capsys, "optimize", "--objective", "branin", "--budget", "2", "--seed", "0",
                        "--storage", f"sqlite:///{tmp_path / 's.db'}", "--study-name", "s", "--out", tmp_path / "o")
    assert code == 2 and "seed" in err
    assert "━" not in err and "best" not in err, err


def test_python_dash_m_and_version():
    from porofilm import __version__

    result = subprocess.run([sys.executable, "-m", "porofilm", "--version"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"porofilm {__version__}"


def help_text(monkeypatch, capsys, *verb):
    monkeypatch.setattr(sys, "argv", ["porofilm", *verb, "--help"])
    monkeypatch.setenv("COLUMNS", "200")
    with pytest.raises(SystemExit):
        cli.main()
    return " ".join(capsys.readouterr().out.split())


def test_help_shows_ranges_scenarios_and_the_cluster_table(monkeypatch, capsys):
    from porofilm.families import family, family_names
    from porofilm.scenario import named_scenarios

    simulate = help_text(monkeypatch, capsys, "simulate")
    for name in family_names():
        low, high = family(name).d_bar_range
        assert f"{name} {low:g}..{high:g}" in simulate
    for name in named_scenarios():
        assert name in simulate
    assert "1..15" in simulate
    optimize = help_text(monkeypatch, capsys, "optimize")
    assert "[cluster]" in optimize
    for verb in ("simulate", "optimize", "characterize", "reproduce", "demo"):
        assert "--threads" in help_text(monkeypatch, capsys, verb), verb


def test_resuming_a_run_written_with_other_columns_exits_2_naming_the_file(monkeypatch, capsys, tmp_path):
    from porofilm.run_directory import prepare, with_overrides
    from porofilm.scenario import load_scenario

    prepare(with_overrides(load_scenario("quick"), steps=1), tmp_path / "run").run()
    table = tmp_path / "run" / "zprofile.csv"
    table.write_text(table.read_text().replace("n_eps,", "", 1))  # a column an older version lacked
    code, err = run_cli(monkeypatch, capsys, "simulate", "--resume", tmp_path / "run", "--steps", "2")
    assert code == 2, err
    assert str(table) in err and "another version" in err
