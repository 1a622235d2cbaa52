"""Builders of small synthetic studies and simulation output directories for the tests."""

import json
from pathlib import Path

import numpy as np


def smooth_objective(n_unit: float, d_bar: float) -> float:
    """A smooth stand-in for N_bio on the lattice family, highest at n_unit 4, d_bar 0.4."""
    return 30000.0 - 60.0 * (n_unit - 4.0) ** 2 - 40000.0 * (d_bar - 0.4) ** 2


def add_family_study(storage: str, name: str, acquisition: str, seed: int, count: int,
                     family: str = "lattice", spread: float = 200.0, failures: int = 0):
    """A study in the optimizer's format with ``count`` COMPLETE trials of the smooth objective
    plus seeded noise and ``failures`` FAIL trials; returns (study, values)."""
    import optuna
    from optuna.distributions import FloatDistribution, IntDistribution

    from porofilm.analysis.design_space import family_bounds

    bounds = family_bounds(family)
    rng = np.random.default_rng(seed)
    study = optuna.create_study(storage=storage, study_name=name, direction="maximize")
    for key, value in {"family": family, "acquisition": acquisition, "seed": seed, "steps": None,
                       "direction": "maximize", "objective_kind": "family"}.items():
        study.set_user_attr(key, value)
    dists = {"n_unit": IntDistribution(1, 15), "d_bar": FloatDistribution(bounds.d_min, bounds.d_max)}
    values = []
    for i in range(count + failures):
        params = {"n_unit": int(rng.integers(1, 16)), "d_bar": float(rng.uniform(bounds.d_min, bounds.d_max))}
        attrs = {"seed": 1000 + i, "phase": "sobol" if i < 8 else "bo", "wall_s": 1.0, "host": "test"}
        if i % 7 == 3 and failures:
            failures -= 1
            study.add_trial(optuna.trial.create_trial(params=params, distributions=dists,
                                                      state=optuna.trial.TrialState.FAIL,
                                                      user_attrs={**attrs, "error": "diverged"}))
            continue
        value = smooth_objective(**params) + spread * rng.standard_normal()
        values.append(value)
        study.add_trial(optuna.trial.create_trial(params=params, distributions=dists, value=value,
                                                  user_attrs=attrs))
    return study, np.array(values)


def write_run(path: Path, *, family: str = "lattice", n_unit: int | None = 4,
              d_bar: float | None = 0.4, seed: int = 1, growth: float = 1.0, n_bio: int = 30000,
              images: bool = True) -> Path:
    """A small simulation output directory: total particles 1000 exp(growth * step / 15000)
    rounded, split 55/45 between HET and EPS; z profiles at steps 6000 and 12000 with counts
    ``step // 1000 * (100 - slice)`` in 100 slices of 0.5 um."""
    path.mkdir(parents=True, exist_ok=True)
    summary = {"n_bio": n_bio, "steps": 15000, "seed": seed, "wall_s": 12.5, "particle_steps": 1e8,
               "family": family, "n_unit": n_unit, "d_bar": d_bar, "n_het": 100, "n_eps": 80}
    (path / "summary.json").write_text(json.dumps(summary))
    steps = np.arange(0, 15001, 100)
    total = np.round(1000 * np.exp(growth * steps / 15000)).astype(int)
    het = (total * 55) // 100
    lines = ["step,time_s,n_het,n_eps,mass_het,mass_eps,mean_s,mean_o2,n_objective"]
    for s, h, t in zip(steps, het, total):
        lines.append(f"{s},{10 * s},{h},{t - h},1e-14,1e-15,5e-5,9e-5,0")
    (path / "timeseries.csv").write_text("\n".join(lines) + "\n")
    lines = ["step,z_lo_m,z_hi_m,n_het,n_eps,n_total"]
    for s in (6000, 12000):
        for k in range(100):
            count = s // 1000 * (100 - k)
            lines.append(f"{s},{k * 5e-7:.6e},{(k + 1) * 5e-7:.6e},{count // 2},{count - count // 2},{count}")
    (path / "zprofile.csv").write_text("\n".join(lines) + "\n")
    if images:
        from PIL import Image

        for kind in ("render", "slice"):
            Image.new("RGB", (40, 30), (30, 90, 160)).save(path / f"{kind}_step15000.png")
    return path


def scenario_mapping(*, seed: int, family: str = "membrane", n_unit: int | None = 4, d_bar: float | None = 0.3,
                     box_m=(20e-6, 20e-6, 50e-6), steps: int = 12000, mode: str = "nufeb",
                     contact: str = "nufeb") -> dict:
    """The parts of a stored scenario (checkpoint.h5's JSON) that the report reads."""
    return {
        "name": "quick", "steps": steps, "seed": seed,
        "box": {"lx_m": box_m[0], "ly_m": box_m[1], "lz_m": box_m[2], "periodic_x": True, "periodic_y": True},
        "regions": {"initial_z_m": [0.0, 12.5e-6], "material_z_m": [12.5e-6, 37.5e-6],
                    "objective_z_m": [37.5e-6, box_m[2]]},
        "inoculum": {"count": 160, "region_z_m": [0.0, 12.5e-6], "cells": []},
        "integration": {"dt_s": 10.0, "biology_every": 100},
        "nutrients": {"mode": mode},
        "scaffold": {"family": family, "n_unit": n_unit, "d_bar": d_bar, "contact": contact},
    }


def write_checkpoint_scenario(path: Path, scenario: dict) -> None:
    """A checkpoint.h5 that holds only the scenario attribute (as the simulator writes it)."""
    import h5py

    path.mkdir(parents=True, exist_ok=True)
    with h5py.File(path / "checkpoint.h5", "w") as handle:
        handle.attrs["scenario"] = json.dumps(scenario)


def add_study_with_runs(storage: str, root: Path, name: str, trials: list[tuple[int, float, float, int]], *,
                        family: str = "membrane", acquisition: str = "logei", box_m=(20e-6, 20e-6, 50e-6),
                        steps: int = 12000):
    """A family study whose trials (n_unit, d_bar, N_bio, seed) each name a run directory
    holding summary.json and a checkpoint.h5 with the scenario; steps is left unset in the
    study's attributes, as the demo does."""
    import optuna
    from optuna.distributions import FloatDistribution, IntDistribution

    from porofilm.analysis.design_space import family_bounds

    bounds = family_bounds(family)
    study = optuna.create_study(storage=storage, study_name=name, direction="maximize")
    for key, value in {"family": family, "acquisition": acquisition, "seed": 0, "steps": None,
                       "direction": "maximize", "objective_kind": "family", "parameters": "n_unit,d_bar"}.items():
        study.set_user_attr(key, value)
    dists = {"n_unit": IntDistribution(1, 15), "d_bar": FloatDistribution(bounds.d_min, bounds.d_max)}
    for n_unit, d_bar, value, seed in trials:
        run_dir = root / f"{name}_n{n_unit}_d{d_bar:g}_s{seed}"
        write_run(run_dir, family=family, n_unit=n_unit, d_bar=d_bar, seed=seed, n_bio=int(value), images=False)
        write_checkpoint_scenario(run_dir, scenario_mapping(seed=seed, family=family, n_unit=n_unit, d_bar=d_bar,
                                                            box_m=box_m, steps=steps))
        study.add_trial(optuna.trial.create_trial(
            params={"n_unit": n_unit, "d_bar": d_bar}, distributions=dists, value=float(value),
            user_attrs={"seed": seed, "run_dir": str(run_dir)}))
    return study


def write_unconfined_run(path: Path, *, seed: int, n_bio: int, box_m=(20e-6, 20e-6, 50e-6),
                         steps: int = 12000) -> Path:
    """An unconfined reference run with its scenario in checkpoint.h5."""
    write_run(path, family="unconfined", n_unit=None, d_bar=None, seed=seed, n_bio=n_bio, images=False)
    write_checkpoint_scenario(path, scenario_mapping(seed=seed, family="none", n_unit=None, d_bar=None,
                                                     box_m=box_m, steps=steps))
    return path


def add_test_function_study(storage: str, name: str, values_at: list[tuple[int, float, float]]):
    """A minimize study of a test function over the parameters n_unit (integer, [1, 15]) and
    d_bar ([0, 15]), as `porofilm optimize --objective branin-mi` stores it."""
    import optuna
    from optuna.distributions import FloatDistribution, IntDistribution

    study = optuna.create_study(storage=storage, study_name=name, direction="minimize")
    for key, value in {"family": "branin-mi", "acquisition": "logei", "seed": 0, "steps": None,
                       "direction": "minimize", "objective_kind": "test", "parameters": "n_unit,d_bar"}.items():
        study.set_user_attr(key, value)
    dists = {"n_unit": IntDistribution(1, 15), "d_bar": FloatDistribution(0.0, 15.0)}
    for k, (n_unit, d_bar, value) in enumerate(values_at):
        study.add_trial(optuna.trial.create_trial(params={"n_unit": n_unit, "d_bar": d_bar}, distributions=dists,
                                                  value=value, user_attrs={"seed": 100 + k}))
    return study
