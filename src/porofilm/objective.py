"""The design study's objective: a scaffold design -> one simulation -> N_bio (SPEC section 8)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from porofilm.evaluation import EvaluationResult
from porofilm.families import ScaffoldFamily, family, family_names, register_family
from porofilm.run_directory import run_scenario, with_overrides
from porofilm.scenario import Scenario, load_scenario


@dataclass(frozen=True)
class Quantity:
    """A named number of an evaluated design that a study may optimize or constrain.

    known_before_run: computed from the geometry alone (no simulation); direction: what a
    study does with it unless told otherwise ("maximize" or "minimize"); meaning: one line,
    with the unit.
    """

    name: str
    known_before_run: bool
    direction: str
    meaning: str


QUANTITIES = {q.name: q for q in (
    Quantity("n_bio", False, "maximize", "particles in the objective region at the end of the run (count)"),
    Quantity("n_het", False, "maximize", "HET cells at the end of the run (count)"),
    Quantity("n_eps", False, "maximize", "EPS particles at the end of the run (count)"),
    Quantity("solid_fraction", True, "minimize", "solid volume / material-region volume (material used)"),
    Quantity("solid_fraction_box", True, "minimize", "solid volume / box volume"),
    Quantity("porosity", True, "maximize", "1 - solid_fraction"),
    Quantity("wetted_area_m2", True, "maximize", "solid-fluid interface area (m^2)"),
    Quantity("throat_diameter_m", True, "maximize", "largest sphere that crosses the material (m)"),
    Quantity("min_feature_m", True, "maximize", "thinnest solid part, what a printer must resolve (m)"),
)}
"""The quantities a family objective reports (:attr:`EvaluationResult.quantities`), by name."""


def geometry_quantities(metrics) -> dict[str, float]:
    """The quantities known before a run, from a scaffold's
    :class:`~porofilm.geometry.base.ScaffoldMetrics`."""
    return {
        "solid_fraction": metrics.solid_fraction_material,
        "solid_fraction_box": metrics.solid_fraction_box,
        "porosity": metrics.porosity,
        "wetted_area_m2": metrics.wetted_area_m2,
        "throat_diameter_m": metrics.throat_diameter_m,
        "min_feature_m": metrics.min_feature_m,
    }


@dataclass(frozen=True)
class FamilyObjective:
    """Picklable objective ``(params, seed) -> EvaluationResult`` for one scaffold family.

    params: {"n_unit": int, "d_bar": float}. The run goes to
    ``out_root/<family>_n<N>_d<D>_s<seed>`` (prefixed by the base scenario's name when that is not
    a family's own, e.g. ``quick-membrane_...``); a finished run there is read back and an interrupted
    one resumed, so re-evaluating a design never repeats work. value = N_bio, the number of
    particles whose centre lies in the objective region at the end; quantities: the run's
    counts and the geometry's measures (:data:`QUANTITIES`). A design whose pores are
    narrower than any cell (:func:`blocked_design`) is 0 without a run: info then holds
    ``blocked: True`` and the throat diameter in m, quantities N_bio = 0 and the geometry, and
    there is no run directory.

    It carries its family's registry entry, so that a worker process evaluating it knows a
    family registered outside porofilm (unpickling the entry imports the module of its class).
    """

    entry: ScaffoldFamily
    out_root: str
    base: Scenario

    @property
    def family(self) -> str:
        return self.entry.name

    def run_dir(self, params: Mapping[str, float], seed: int) -> Path:
        name = f"{self.family}_n{int(params['n_unit']):02d}_d{float(params['d_bar']):.6f}_s{seed}"
        if self.base.name not in (self.family, *family_names()):
            name = f"{self.base.name}-{name}"  # runs of different base scenarios never share a folder
        return Path(self.out_root) / name

    def feasible(self, params: Mapping[str, float]) -> bool:
        """False for a design whose scaffold blocks every cell (its value is known to be 0)."""
        register_family(self.entry)
        return not blocked_design(self.base, self.family, params)

    def known_quantities(self, params: Mapping[str, float]) -> dict[str, float]:
        """The quantities known without a run (:data:`QUANTITIES`, the geometry's measures)."""
        register_family(self.entry)
        return geometry_quantities(_scaffold(self.base, self.family, params).metrics())

    def __call__(self, params: Mapping[str, float], seed: int) -> EvaluationResult:
        register_family(self.entry)
        geometry = self.known_quantities(params)
        if blocked_design(self.base, self.family, params):
            return EvaluationResult(value=0.0, info={"blocked": True, "throat_diameter_m": geometry["throat_diameter_m"]},
                                    quantities={**geometry, "n_bio": 0})
        scenario = with_overrides(
            self.base, seed=int(seed), family=self.family, n_unit=int(params["n_unit"]), d_bar=float(params["d_bar"])
        )
        run_dir = self.run_dir(params, seed)
        started = time.perf_counter()
        summary = run_scenario(scenario, run_dir)
        return EvaluationResult(
            value=float(summary.n_bio),
            info={
                "run_dir": str(run_dir),
                "n_het": summary.n_het,
                "n_eps": summary.n_eps,
                "steps": summary.steps,
                "sim_wall_s": round(time.perf_counter() - started, 3),
            },
            quantities={**geometry, "n_bio": summary.n_bio, "n_het": summary.n_het, "n_eps": summary.n_eps},
        )


def _scaffold(base: Scenario, family: str, params: Mapping[str, float]):
    from porofilm.sim.scaffold_build import scaffold_for

    return scaffold_for(with_overrides(base, family=family, n_unit=int(params["n_unit"]), d_bar=float(params["d_bar"])))


def blocked_design(base: Scenario, family: str, params: Mapping[str, float]) -> bool:
    """True when the design's narrowest throat is narrower than ``base``'s initial cell diameter
    (:meth:`porofilm.geometry.base.Scaffold.blocks_cell`): no cell can cross the material, so
    N_bio is 0 without simulating. params: {"n_unit": int, "d_bar": float}."""
    return _scaffold(base, family, params).blocks_cell(base.cells.initial_diameter_m)


def family_objective(
    name: str, *, steps: int | None, out_root: Path, scenario: Scenario | str | None = None
) -> FamilyObjective:
    """The objective of the registered family ``name`` on its default scenario (the paper's
    box for the paper's families) or on ``scenario``, ``steps`` long."""
    entry = family(name)
    base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario or entry.default_scenario)
    if steps is not None:
        base = dataclasses.replace(base, steps=int(steps))
    Path(out_root).mkdir(parents=True, exist_ok=True)
    return FamilyObjective(entry=entry, out_root=str(out_root), base=base)


@dataclass(frozen=True)
class FamilyGeometry:
    """The geometry of family designs on one base scenario, for the report
    (:mod:`porofilm.analysis.front`): ``quantities(family, design)`` (:data:`QUANTITIES`
    known before a run) and ``slice(family, design)``, the design cut at the material
    region's mid-height as (solid (n_v, n_h) booleans, extent in um (x0, x1, y0, y1), what
    the cut is)."""

    base: Scenario
    resolution: int = 120

    def quantities(self, family: str, design: Mapping[str, float]) -> dict[str, float]:
        return geometry_quantities(_scaffold(self.base, family, design).metrics())

    def slice(self, family: str, design: Mapping[str, float]):
        scaffold = _scaffold(self.base, family, design)
        z0, z1 = self.base.regions.material_z_m
        lx, ly, _ = self.base.box.lengths
        mid = 0.5 * (z0 + z1)
        return (scaffold.plane_solid("z", mid, self.resolution), (0.0, lx * 1e6, 0.0, ly * 1e6),
                f"z = {mid * 1e6:.1f} um (x-y plane, {lx * 1e6:.0f} x {ly * 1e6:.0f} um)")


def family_geometry_of_runs(run_dirs) -> FamilyGeometry | None:
    """The :class:`FamilyGeometry` of the scenario of the first of ``run_dirs`` that holds a
    checkpoint (None when none does)."""
    from porofilm.run_directory import scenario_of_run

    for run_dir in run_dirs:
        scenario = scenario_of_run(Path(run_dir)) if run_dir else None
        if scenario is not None:
            return FamilyGeometry(scenario)
    return None
