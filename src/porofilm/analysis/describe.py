"""What a study ran and what its axes are called, read from the study and its run directories.

``scenario_facts`` condenses a run's stored scenario (``runs.read_scenario``) into the facts a
reader needs (box, steps, nutrient mode, scaffold contact law, regions, inoculum, seed; lengths
in um); ``study_scenario`` finds them for a study through its trials' run directories;
``study_labels`` names the objective and the design variables of a study for axes, legends,
captions and tables: N_bio and the scaffold variables for a family study, the function's own
names for a test function.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from porofilm.analysis.run_results import read_scenario
from porofilm.analysis.trace import StudyTrace

UM = 1e6


def _um(values) -> list[float]:
    return [round(float(v) * UM, 6) for v in values]


def scenario_facts(scenario: dict) -> dict:
    """The facts of one stored scenario: name, box_um (x, y, z), periodic_xy, steps, dt_s,
    simulated_time_s, nutrient_mode, scaffold (family, n_unit, d_bar, contact law; None
    without a scaffold), objective_region_um, material_region_um, inoculum (count,
    region_um) and seed. Lengths in um, times in s."""
    box = scenario.get("box", {})
    regions = scenario.get("regions", {})
    inoculum = scenario.get("inoculum", {})
    scaffold = scenario.get("scaffold", {})
    integration = scenario.get("integration", {})
    steps = scenario.get("steps")
    dt_s = integration.get("dt_s")
    family = scaffold.get("family", "none")
    return {
        "name": scenario.get("name"),
        "box_um": _um([box.get("lx_m", 0.0), box.get("ly_m", 0.0), box.get("lz_m", 0.0)]),
        "periodic_xy": [bool(box.get("periodic_x", True)), bool(box.get("periodic_y", True))],
        "steps": int(steps) if steps is not None else None,
        "dt_s": dt_s,
        "simulated_time_s": steps * dt_s if steps is not None and dt_s is not None else None,
        "nutrient_mode": scenario.get("nutrients", {}).get("mode"),
        "scaffold": None if family in ("none", "", None) else {
            "family": family, "n_unit": scaffold.get("n_unit"), "d_bar": scaffold.get("d_bar"),
            "contact": scaffold.get("contact")},
        "objective_region_um": _um(regions.get("objective_z_m", ())) or None,
        "material_region_um": _um(regions.get("material_z_m", ())) or None,
        "inoculum": {"count": int(inoculum.get("count", 0)) + len(inoculum.get("cells", ())),
                     "region_um": _um(inoculum.get("region_z_m", ())) or None},
        "seed": scenario.get("seed"),
    }


SHARED_FACTS = ("name", "box_um", "periodic_xy", "steps", "dt_s", "simulated_time_s", "nutrient_mode",
                "objective_region_um", "material_region_um", "inoculum")


def shared_facts(facts: list[dict]) -> dict | None:
    """The facts every run shares (SHARED_FACTS), with the scaffold contact law where all
    scaffolded runs share one; a fact the runs disagree on reads "varies"."""
    if not facts:
        return None
    out = {}
    for key in SHARED_FACTS:
        values = [f[key] for f in facts]
        out[key] = values[0] if all(v == values[0] for v in values) else "varies"
    contacts = {f["scaffold"]["contact"] for f in facts if f["scaffold"]}
    out["scaffold_contact"] = contacts.pop() if len(contacts) == 1 else ("varies" if contacts else None)
    return out


def study_scenario(trace: StudyTrace) -> tuple[dict | None, int]:
    """(facts shared by the study's runs, number of run directories whose scenario was read);
    (None, 0) when no trial names a readable run directory."""
    facts = []
    for run_dir in dict.fromkeys(d for d in trace.run_dirs if d):
        scenario = read_scenario(Path(run_dir))
        if scenario is not None:
            facts.append(scenario_facts(scenario))
    return shared_facts(facts), len(facts)


FAMILY_VARIABLES = {
    "n_unit": ("unit cells per side", r"$N_\mathrm{unit}$", "N_unit"),
    "d_bar": ("size ratio", r"$\bar{D}$", "D"),
}


@dataclass(frozen=True)
class StudyLabels:
    """Names of a study's objective and variables.

    objective: short plain name ("N_bio", "branin-mi value"); objective_axis: the axis label
    with its unit (mathtext); objective_text: the same in plain text; variables: parameter
    name -> (axis label, short plain name); description: what the study is, in words;
    unit: the objective's unit ("particles", or "" for a dimensionless test function)."""

    objective: str
    objective_axis: str
    objective_text: str
    variables: dict
    description: str
    unit: str
    maximize: bool

    def axis(self, name: str) -> str:
        return self.variables.get(name, (name, name))[0]

    def short(self, name: str) -> str:
        return self.variables.get(name, (name, name))[1]


def region_text(region_um, box_um=None) -> str:
    """"in z >= 37.5 um" (a region up to the box top), "in z 10-20 um", or "in the objective
    region" when the region is unknown or varies between runs."""
    if not isinstance(region_um, list) or len(region_um) != 2:
        return "in the objective region"
    top = box_um[2] if isinstance(box_um, list) and len(box_um) == 3 else None
    if top is not None and abs(region_um[1] - top) <= 1e-9 * max(top, 1.0):
        return f"in z >= {region_um[0]:g} um"
    return f"in z {region_um[0]:g}-{region_um[1]:g} um"


def study_labels(trace: StudyTrace, facts: dict | None = None) -> StudyLabels:
    """Labels for ``trace``; ``facts`` (shared_facts of its runs) gives the objective region."""
    verb = "maximized" if trace.maximize else "minimized"
    if trace.is_family_study:
        where = region_text((facts or {}).get("objective_region_um"), (facts or {}).get("box_um"))
        variables = {name: (f"{words} {symbol}", short) for name, (words, symbol, short) in FAMILY_VARIABLES.items()}
        return StudyLabels(
            objective="N_bio",
            objective_axis=r"$N_\mathrm{bio}$ (particles " + where + ")",
            objective_text=f"N_bio (particles {where})",
            variables=variables,
            description=f"{trace.family} scaffold study, N_bio {verb}",
            unit="particles",
            maximize=trace.maximize,
        )
    variables = {name: (name, name) for name in trace.parameters}
    if trace.objective_kind == "test":
        name = f"{trace.family} value"
        description = f"test function {trace.family}, {verb}"
    else:
        name = "objective"
        description = f"{trace.family} objective, {verb}"
    return StudyLabels(objective=name, objective_axis=f"{name} ({verb})", objective_text=f"{name} ({verb})",
                       variables=variables, description=description, unit="", maximize=trace.maximize)
