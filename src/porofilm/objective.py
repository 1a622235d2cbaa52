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
class FamilyObjective:
    """Picklable objective ``(params, seed) -> EvaluationResult`` for one scaffold family.

    params: {"n_unit": int, "d_bar": float}. The run goes to
    ``out_root/<family>_n<N>_d<D>_s<seed>`` (prefixed by the base scenario's name when that is not
    a family's own, e.g. ``quick-membrane_...``); a finished run there is read back and an interrupted
    one resumed, so re-evaluating a design never repeats work. value = N_bio, the number of
    particles whose centre lies in the objective region at the end. A design whose pores are
    narrower than any cell (:func:`blocked_design`) is 0 without a run: info then holds
    ``blocked: True`` and the throat diameter in m, and no run directory.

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

    def __call__(self, params: Mapping[str, float], seed: int) -> EvaluationResult:
        register_family(self.entry)
        if blocked_design(self.base, self.family, params):
            return EvaluationResult(value=0.0, info={"blocked": True, "throat_diameter_m": _throat_m(
                self.base, self.family, params)})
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
        )


def _scaffold(base: Scenario, family: str, params: Mapping[str, float]):
    from porofilm.sim.scaffold_build import scaffold_for

    return scaffold_for(with_overrides(base, family=family, n_unit=int(params["n_unit"]), d_bar=float(params["d_bar"])))


def _throat_m(base: Scenario, family: str, params: Mapping[str, float]) -> float:
    return float(_scaffold(base, family, params).metrics().throat_diameter_m)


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
