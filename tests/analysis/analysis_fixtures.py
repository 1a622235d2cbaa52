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
