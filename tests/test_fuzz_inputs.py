"""Property-based fuzzing of the scenario loader and of every verb's options: random input
either loads (or runs up to the point where the work would start) or is refused with an
InputError (exit code 2); nothing else escapes. A few examples in the default suite; many with
``pytest -m fuzz``."""

import dataclasses
import json
import math
import os
import sys
import typing

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from porofilm import cli
from porofilm.errors import InputError
from porofilm.nutrients import NutrientParams
from porofilm.scenario import Scenario, load_scenario, named_scenarios, scenario_from_mapping

FUZZ = os.environ.get("POROFILM_FUZZ_EXAMPLES")
DEFAULT = settings(max_examples=int(FUZZ) if FUZZ else 15, deadline=None, derandomize=True,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
MANY = settings(max_examples=400, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

numbers = st.one_of(
    st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 1e-6, 5e-5, 2e-6, 1e-2, 0.5, 3, 30, 1000]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=12))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4), max_leaves=8)


def _schema(cls) -> dict:
    """Field name -> nested schema (a dict) or None, from the scenario's dataclasses."""
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        args = [a for a in typing.get_args(hint) if dataclasses.is_dataclass(a)]
        target = hint if dataclasses.is_dataclass(hint) else (args[0] if args else None)
        out[f.name] = _schema(target) if target is not None else None
    return out


SCHEMA = _schema(Scenario)
SCHEMA["nutrients"] = _schema(NutrientParams)


@st.composite
def documents(draw, schema=SCHEMA, depth=0):
    """A mapping over (mostly) the schema's own field names, with random values and now and
    then an unknown field or a table where a value belongs (or the reverse)."""
    names = sorted(schema)
    keys = draw(st.lists(st.one_of(st.sampled_from(names), st.text(min_size=1, max_size=6)), max_size=6, unique=True))
    table = {}
    for key in keys:
        nested = schema.get(key)
        if nested is not None and depth < 2 and draw(st.booleans()):
            table[key] = draw(documents(nested, depth + 1))
        else:
            table[key] = draw(values)
    return table


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    return "[" + ", ".join(_toml_value(v) for v in value) + "]"


def to_toml(table: dict, prefix: str = "") -> str:
    lines = [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    for key, value in table.items():
        if isinstance(value, dict):
            name = f"{prefix}.{json.dumps(key)}" if prefix else json.dumps(key)
            lines.append(f"[{name}]")
            lines.append(to_toml(value, name))
    return "\n".join(lines) + "\n"


def loads_or_refuses(load):
    try:
        return load()
    except InputError as error:
        assert error.field and error.allowed
        return None


def check_mapping(table):
    result = loads_or_refuses(lambda: scenario_from_mapping(table))
    assert result is None or isinstance(result, Scenario)


def check_file(tmp_path, content: bytes):
    path = tmp_path / "fuzz.toml"
    path.write_bytes(content)
    result = loads_or_refuses(lambda: load_scenario(path))
    assert result is None or isinstance(result, Scenario)


@DEFAULT
@given(table=documents())
def test_scenario_mappings_load_or_raise_input_error(table):
    check_mapping(table)


@DEFAULT
@given(table=documents(), garbage=st.binary(max_size=40), cut=st.integers(0, 400))
def test_scenario_files_load_or_raise_input_error(tmp_path, table, garbage, cut):
    text = to_toml(table).encode("utf-8", errors="surrogatepass")
    check_file(tmp_path, text)
    check_file(tmp_path, text[:cut] + garbage)


@pytest.mark.fuzz
@MANY
@given(table=documents(), garbage=st.binary(max_size=80), cut=st.integers(0, 800))
def test_many_scenario_documents(tmp_path, table, garbage, cut):
    check_mapping(table)
    text = to_toml(table).encode("utf-8", errors="surrogatepass")
    check_file(tmp_path, text)
    check_file(tmp_path, text[:cut] + garbage)


class Accepted(BaseException):
    """Raised where a verb would start its work: its input was accepted."""


def _accept(*args, **kwargs):
    raise Accepted


texts = st.one_of(st.text(max_size=10), st.sampled_from(["", "-1", "0", "1", "nan", "inf", "1e9", "abc", " "]))
ints = st.one_of(st.integers(-5, 20), st.sampled_from([10**6, -(10**9), 2**63])).map(str)
floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-2, 2)).map(repr)
families = st.sampled_from(["membrane", "lattice", "spheres", "unconfined", "bogus", ""])
storages = st.sampled_from(["sqlite:///s.db", "sqlite:///none/s.db", "garbage://x", "not-a-url", "journal:j.log",
                            "", "sqlite://", "postgresql://u@h/db", "s.log"])

VERBS = {
    "simulate": {"--steps": ints, "--seed": ints, "--family": families, "--n-unit": ints, "--d-bar": floats,
                 "--nutrients": st.sampled_from(["nufeb", "steady", "uniform", "linear", "x"]),
                 "--inoculum": ints, "--threads": ints, "--out": texts, "--voxel-size": floats,
                 "--scenario": st.sampled_from([*named_scenarios(), "missing.toml", "x", ""])},
    "optimize": {"--family": families, "--objective": st.sampled_from(["branin", "hartmann6", "branin-currin", "nope"]),
                 "--objectives": st.sampled_from(["n_bio,solid_fraction", "max:n_bio,min:porosity", "n_bio", "x,y",
                                                  "branin,currin", "up:n_bio,n_het", ""]),
                 "--constraint": st.sampled_from(["min_feature_m >= 1e-6", "n_bio > 3", "currin <= 7", "bad", "v < 1"]),
                 "--reference-point": st.sampled_from(["0,1", "a,b", "1", "nan,1"]),
                 "--acquisition": st.sampled_from(["logei", "ei", "ucb", "paper-ei", "zz"]), "--budget": ints,
                 "--workers": ints, "--storage": storages, "--steps": ints, "--seed": ints, "--n-init": ints,
                 "--timeout": floats, "--threads": ints, "--out": texts,
                 "--cluster": st.sampled_from(["slurm", "pbs", "k8s"])},
    "characterize": {"--family": families, "--sweep": st.sampled_from(["d_bar=0.1:0.9:3", "n_unit=1:3", "d_bar=a", "x=1"]),
                     "--fix": st.sampled_from(["n_unit=3", "d_bar=0.5", "n_unit=x", "q"]), "--storage": storages,
                     "--replicates": ints, "--steps": ints, "--seed": ints, "--workers": ints, "--threads": ints},
    "report": {"--storage": storages, "--family": families, "--target": texts, "--zprofile-step": ints,
               "--out": texts, "--acquisition": texts},
    "demo": {"--budget": ints, "--workers": ints, "--threads": ints, "--steps": ints, "--out": texts},
    "reproduce": {"--scale": st.sampled_from(["quick", "paper", "huge"]), "--workers": ints, "--threads": ints,
                  "--out": texts, "--dask-scheduler": st.sampled_from(["tcp://127.0.0.1:8786", "garbage", "tcp://:1"])},
}


@st.composite
def invocations(draw, verb):
    options = VERBS[verb]
    chosen = draw(st.lists(st.sampled_from(sorted(options)), max_size=5, unique=True))
    args = [verb]
    for option in chosen:
        args += [option, draw(options[option])]
    return args


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """A scratch folder as the working directory, with every verb's work replaced by Accepted."""
    import porofilm.analysis.characterize
    import porofilm.analysis.report
    import porofilm.optimize.executors
    import porofilm.optimize.study
    import porofilm.reproduce
    import porofilm.sim.simulation

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(porofilm.sim.simulation.Simulation, "run", _accept)
    monkeypatch.setattr(porofilm.optimize.study, "optimize", _accept)
    monkeypatch.setattr(porofilm.optimize.executors.DaskExecutor, "connect", classmethod(_accept))
    monkeypatch.setattr(porofilm.analysis.characterize, "characterize", _accept)
    monkeypatch.setattr(porofilm.analysis.report, "build_report", _accept)
    monkeypatch.setattr(porofilm.reproduce, "demo", _accept)
    monkeypatch.setattr(porofilm.reproduce, "reproduce", _accept)
    monkeypatch.setattr("porofilm.commands.optimize.jobqueue_cluster", _accept)
    return tmp_path


def accepted_or_refused(monkeypatch, args):
    """Run ``porofilm ARGS``: the verb accepted its input, or exited with code 0 or 2."""
    monkeypatch.setattr(sys, "argv", ["porofilm", *args])
    try:
        cli.main()
    except Accepted:
        return "accepted"
    except SystemExit as stop:
        assert stop.code in (0, 2, None), (args, stop.code)
        return "refused" if stop.code == 2 else "done"
    return "done"


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_every_verb_accepts_or_refuses_its_options(sandbox, monkeypatch, capsys, verb):
    outcomes = set()

    @DEFAULT
    @given(args=invocations(verb))
    def check(args):
        outcomes.add(accepted_or_refused(monkeypatch, args))
        capsys.readouterr()

    check()
    assert "refused" in outcomes
    # the bare verb with its defaults is accepted (or needs a required option)
    outcomes.add(accepted_or_refused(monkeypatch, [verb]))
    assert outcomes & {"accepted", "refused"}


@pytest.mark.fuzz
@pytest.mark.parametrize("verb", sorted(VERBS))
def test_every_verb_many_options(sandbox, monkeypatch, capsys, verb):
    @MANY
    @given(args=invocations(verb))
    def check(args):
        accepted_or_refused(monkeypatch, args)
        capsys.readouterr()

    check()


@pytest.mark.parametrize("args", [
    ["simulate", "--scenario", "quick", "--steps", "3"],
    ["optimize", "--objective", "branin", "--budget", "3"],
    ["characterize", "--family", "membrane", "--fix", "n_unit=3", "--sweep", "d_bar=0.1:0.9:3", "--storage", "sqlite:///s.db"],
    ["demo", "--budget", "3", "--steps", "10"],
    ["reproduce", "--scale", "quick"],
])
def test_valid_options_reach_the_work(sandbox, monkeypatch, capsys, args):
    assert accepted_or_refused(monkeypatch, args) == "accepted", capsys.readouterr().err
