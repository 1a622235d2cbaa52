"""Scenarios: everything one simulation needs, as frozen validated parameter objects.

A scenario is read from a TOML file (or one of the named files shipped in
``porofilm/scenarios``). Every table maps onto one dataclass below; unknown fields, bad types and
out-of-range values raise :class:`porofilm.errors.InputError` naming the field. SI units
throughout; the defaults are NUFEB v1's as used by the seed study (Zhai & Yeo 2023).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from porofilm.errors import InputError
from porofilm.families import family, family_names, is_family
from porofilm.nutrients import NutrientParams
from porofilm.params import MonodParams
from porofilm.tomlconfig import build, read_toml
from porofilm.validation import (
    check_choice,
    check_int_range,
    check_non_negative,
    check_positive,
    check_range,
)

RANDOM_CLOSE_PACKING = 0.64
"""Largest volume fraction that randomly placed cells of the inoculum may fill."""


@dataclass(frozen=True)
class BoxSpec:
    """Simulation box [0, lx] x [0, ly] x [0, lz] (m); x and y periodic or walled, z walled."""

    lx_m: float = 50e-6
    ly_m: float = 50e-6
    lz_m: float = 50e-6
    periodic_x: bool = True
    periodic_y: bool = True

    def __post_init__(self) -> None:
        for name in ("lx_m", "ly_m", "lz_m"):
            check_range(f"box.{name}", getattr(self, name), 2e-6, 1e-2, "m")

    @property
    def lengths(self) -> tuple[float, float, float]:
        return (self.lx_m, self.ly_m, self.lz_m)

    @property
    def periodic(self) -> tuple[bool, bool, bool]:
        return (self.periodic_x, self.periodic_y, False)


@dataclass(frozen=True)
class RegionsSpec:
    """The seed study's regions along z (m): initial biomass, material, objective."""

    initial_z_m: tuple[float, float] = (0.0, 12.5e-6)
    material_z_m: tuple[float, float] = (12.5e-6, 37.5e-6)
    objective_z_m: tuple[float, float] = (37.5e-6, 50e-6)

    def __post_init__(self) -> None:
        for name in ("initial_z_m", "material_z_m", "objective_z_m"):
            low, high = getattr(self, name)
            check_non_negative(f"regions.{name}[0]", low, "m")
            if not high > low:
                raise InputError(f"regions.{name}", (low, high), "must be [low, high] with high > low")


@dataclass(frozen=True)
class CellParams:
    """Particle properties (SPEC sections 1, 3, 4)."""

    het_density_kg_m3: float = 150.0
    eps_density_kg_m3: float = 30.0
    initial_diameter_m: float = 1.0e-6
    division_diameter_m: float = 1.36e-6
    eps_ratio: float = 1.3

    def __post_init__(self) -> None:
        check_positive("cells.het_density_kg_m3", self.het_density_kg_m3, "kg/m^3")
        check_positive("cells.eps_density_kg_m3", self.eps_density_kg_m3, "kg/m^3")
        check_range("cells.initial_diameter_m", self.initial_diameter_m, 1e-8, 1e-4, "m")
        check_range(
            "cells.division_diameter_m", self.division_diameter_m, self.initial_diameter_m * 1.0001, 1e-4, "m"
        )
        check_range("cells.eps_ratio", self.eps_ratio, 1.0, 10.0)

    @property
    def initial_mass_kg(self) -> float:
        return self.het_density_kg_m3 * math.pi / 6.0 * self.initial_diameter_m**3


@dataclass(frozen=True)
class InoculumSpec:
    """Initial HET cells: an explicit list of centres (m), or ``count`` placed at random.

    Random cells are uniform in x and y over the box and in z over ``region_z_m``, kept a radius
    away from the walls; their draw uses the run seed.
    """

    count: int = 0
    region_z_m: tuple[float, float] = (0.0, 12.5e-6)
    cells: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        check_int_range("inoculum.count", self.count, 0, 10_000_000)
        low, high = self.region_z_m
        check_non_negative("inoculum.region_z_m[0]", low, "m")
        if not high >= low:
            raise InputError("inoculum.region_z_m", self.region_z_m, "must be [low, high] with high >= low")
        if self.count == 0 and not self.cells:
            raise InputError("inoculum.count", self.count, "must be >= 1 when no explicit cells are given")


@dataclass(frozen=True)
class MechanicsParams:
    """Forces (SPEC section 5). Stiffness in N/m, damping in 1/s, k_e in 1/s^2, drag in kg/s.

    ``adhesion_limited_to_skin``: adhesion acts only on the pairs of NUFEB's epsadh list, within
    maxrad_i + maxrad_j + ``neighbour_skin_m`` of each other per type pair at the last list
    build, maxrad the types' largest radii at the start (``Mechanics.adhesion_cutoffs``); false
    lifts that limit.
    ``verlet_skin_m``: the neighbour list is rebuilt after every biology step and whenever a
    particle moved more than half of it since the last build. NUFEB rebuilds its lists on the
    same rule with its 0.5 um skin, and its adhesion pairs are those of the last build, so the
    default is that skin.
    ``shell_starts_as_mass``: as in NUFEB v1, whose AtomVecBio::init sets every atom's outer mass
    to its mass when a run starts and whose Monod fix first recomputes a HET's from its shell at
    the first biology step, a run binds each HET in adhesion and wall anchoring with its whole
    mass until its first biology step; false: with its shell (empty at the start) throughout.
    """

    contact_stiffness_n_m: float = 1e-4
    contact_damping_per_s: float = 1e-5
    adhesion_stiffness_per_s2: float = 1e8
    neighbour_skin_m: float = 0.5e-6
    adhesion_limited_to_skin: bool = True
    shell_starts_as_mass: bool = True
    wall_stiffness_n_m: float = 2000.0
    wall_damping_per_s: float = 500.0
    wall_tangential_history: bool = True
    wall_friction: float = 1.5
    anchor_stiffness: float = 50.0
    drag_kg_s: float = 1e-5
    verlet_skin_m: float = 0.5e-6

    def __post_init__(self) -> None:
        check_non_negative("mechanics.contact_stiffness_n_m", self.contact_stiffness_n_m, "N/m")
        check_non_negative("mechanics.contact_damping_per_s", self.contact_damping_per_s, "1/s")
        check_non_negative("mechanics.adhesion_stiffness_per_s2", self.adhesion_stiffness_per_s2, "1/s^2")
        check_range("mechanics.neighbour_skin_m", self.neighbour_skin_m, 0.0, 1e-5, "m")
        check_non_negative("mechanics.wall_stiffness_n_m", self.wall_stiffness_n_m, "N/m")
        check_non_negative("mechanics.wall_damping_per_s", self.wall_damping_per_s, "1/s")
        check_non_negative("mechanics.wall_friction", self.wall_friction)
        check_non_negative("mechanics.anchor_stiffness", self.anchor_stiffness)
        check_non_negative("mechanics.drag_kg_s", self.drag_kg_s, "kg/s")
        check_range("mechanics.verlet_skin_m", self.verlet_skin_m, 1e-9, 5e-6, "m")

    @property
    def wall_tangential_stiffness_n_m(self) -> float:
        """k_t = 2/7 k_n (LAMMPS' default for wall/gran hooke/history), 0 when disabled."""
        return 2.0 / 7.0 * self.wall_stiffness_n_m if self.wall_tangential_history else 0.0


@dataclass(frozen=True)
class IntegrationParams:
    """Time stepping (SPEC section 6) and the NUFEB quirks of division (SPEC section 3)."""

    dt_s: float = 10.0
    displacement_limit_m: float = 1e-8
    biology_every: int = 100
    nufeb_division: bool = False

    def __post_init__(self) -> None:
        check_range("integration.dt_s", self.dt_s, 1e-6, 1e4, "s")
        check_range("integration.displacement_limit_m", self.displacement_limit_m, 1e-12, 1e-6, "m")
        check_int_range("integration.biology_every", self.biology_every, 1, 1_000_000)

    @property
    def speed_limit_m_s(self) -> float:
        return self.displacement_limit_m / self.dt_s

    @property
    def dt_bio_s(self) -> float:
        return self.dt_s * self.biology_every


@dataclass(frozen=True)
class GridSpec:
    """Nutrient grid: cells per axis; the spacing must be equal on all axes (m)."""

    shape: tuple[int, int, int] = (30, 30, 30)

    def __post_init__(self) -> None:
        for axis, n in zip("xyz", self.shape):
            check_int_range(f"grid.shape[{axis}]", n, 1, 1024)


SCAFFOLD_CONTACT_LAWS = ("nufeb", "nufeb-layers", "wall")


@dataclass(frozen=True)
class ScaffoldSpec:
    """The porous material: none, a registered family (:mod:`porofilm.families`; the paper's
    membrane, lattice and spheres, SPEC 8) with its design ``n_unit``, ``d_bar``, or a file.

    ``file`` is a voxel image (.npy of booleans, True = solid, or a .tif/.tiff stack) with
    ``voxel_size_m``, or a closed .stl mesh sampled at ``voxel_size_m``.

    ``contact`` chooses how cells meet the solid (``sim.kernels.scaffold``):
      - ``"nufeb"`` (default): as the seed study's scaffold met them: rigid spheres of
        ``particle_diameter_m`` and ``particle_density_kg_m3`` at the points of a cubic lattice
        of ``particle_spacing_m`` that lie inside the solid, each acting on a cell through
        NUFEB's cell-cell contact and EPS adhesion. Grid cells holding such spheres count as
        holding biomass for the nutrients' diffusion factor, as NUFEB counts every atom.
      - ``"nufeb-layers"``: the same spheres smeared over planes parallel to the surface (their
        mean over lateral position), the outermost ``outer_layer_depth_fraction`` x the spacing
        below it: a force along the SDF gradient only, without the lattice's roughness.
      - ``"wall"``: the stiff z-wall law along the SDF gradient.
    """

    family: str = "none"
    n_unit: int = 1
    d_bar: float = 0.5
    file: str = ""
    voxel_size_m: float = 0.5e-6
    contact: str = "nufeb"
    particle_diameter_m: float = 0.5e-6
    particle_spacing_m: float = 0.4e-6
    particle_density_kg_m3: float = 150.0
    outer_layer_depth_fraction: float = 0.5

    def __post_init__(self) -> None:
        check_choice("scaffold.family", self.family, ("none", *family_names(), "file"))
        if is_family(self.family):
            try:
                family(self.family).check_design(self.n_unit, self.d_bar)
            except InputError as error:
                raise InputError(f"scaffold.{error.field}", error.value, error.allowed) from None
        if self.family == "file" and not self.file:
            raise InputError("scaffold.file", self.file, "must name a voxel image or STL file when family = 'file'")
        check_positive("scaffold.voxel_size_m", self.voxel_size_m, "m")
        check_choice("scaffold.contact", self.contact, SCAFFOLD_CONTACT_LAWS)
        check_range("scaffold.particle_diameter_m", self.particle_diameter_m, 1e-8, 1e-5, "m")
        check_range("scaffold.particle_spacing_m", self.particle_spacing_m, 1e-8, self.particle_diameter_m, "m")
        check_positive("scaffold.particle_density_kg_m3", self.particle_density_kg_m3, "kg/m^3")
        check_range("scaffold.outer_layer_depth_fraction", self.outer_layer_depth_fraction, 0.0, 1.0)

    @property
    def rigid_particles(self) -> bool:
        """Whether cells meet the solid as the seed study's lattice of rigid spheres."""
        return self.contact in ("nufeb", "nufeb-layers")

    @property
    def particle_mass_kg(self) -> float:
        """Mass of one rigid scaffold sphere (kg)."""
        return self.particle_density_kg_m3 * math.pi / 6.0 * self.particle_diameter_m**3


@dataclass(frozen=True)
class OutputParams:
    """What a run writes and when (steps). The time series gets a row every biology step."""

    profile_every: int = 1000
    profile_slices: int = 100
    snapshot_every: int = 5000
    checkpoint_every: int = 1000

    def __post_init__(self) -> None:
        check_int_range("output.profile_every", self.profile_every, 0, 10**9)
        check_int_range("output.profile_slices", self.profile_slices, 1, 100_000)
        check_int_range("output.snapshot_every", self.snapshot_every, 0, 10**9)
        check_int_range("output.checkpoint_every", self.checkpoint_every, 0, 10**9)


@dataclass(frozen=True)
class Scenario:
    """One simulation: the box, its contents, the physics and the run length."""

    name: str = "custom"
    steps: int = 15000
    seed: int = 1
    box: BoxSpec = field(default_factory=BoxSpec)
    regions: RegionsSpec = field(default_factory=RegionsSpec)
    cells: CellParams = field(default_factory=CellParams)
    inoculum: InoculumSpec = field(default_factory=lambda: InoculumSpec(count=1000))
    growth: MonodParams = field(default_factory=MonodParams)
    mechanics: MechanicsParams = field(default_factory=MechanicsParams)
    integration: IntegrationParams = field(default_factory=IntegrationParams)
    grid: GridSpec = field(default_factory=GridSpec)
    nutrients: NutrientParams | None = field(default_factory=NutrientParams)
    scaffold: ScaffoldSpec = field(default_factory=ScaffoldSpec)
    output: OutputParams = field(default_factory=OutputParams)

    def __post_init__(self) -> None:
        check_int_range("steps", self.steps, 0, 10**9)
        check_int_range("seed", self.seed, 0, 2**63 - 1)
        box = self.box
        radius = self.cells.initial_diameter_m / 2
        if min(box.lengths) < 2 * self.cells.division_diameter_m:
            raise InputError(
                "box", box.lengths, f"every side must be >= {2 * self.cells.division_diameter_m:g} m (two dividing cells)"
            )
        spacing = self.grid_spacing_m
        for axis, (length, n) in enumerate(zip(box.lengths, self.grid.shape)):
            if not math.isclose(length / n, spacing, rel_tol=1e-9):
                raise InputError(
                    "grid.shape", self.grid.shape, f"must give equal spacing on all axes: box / shape = "
                    f"{[f'{length / n:g}' for length, n in zip(box.lengths, self.grid.shape)]} m"
                )
        for k, cell in enumerate(self.inoculum.cells):
            for axis, (x, length) in enumerate(zip(cell, box.lengths)):
                if not (radius <= x <= length - radius):
                    raise InputError(
                        f"inoculum.cells[{k}][{'xyz'[axis]}]", x,
                        f"must lie in [{radius:g}, {length - radius:g}] m (inside the box by a cell radius)",
                    )
        low, high = self.inoculum.region_z_m
        if self.inoculum.count and not (high <= box.lz_m and high - low >= 0 and low + radius <= box.lz_m - radius):
            raise InputError(
                "inoculum.region_z_m", self.inoculum.region_z_m, f"must lie inside [0, {box.lz_m:g}] m"
            )
        self._check_inoculum_fits()
        for name in ("initial_z_m", "material_z_m", "objective_z_m"):
            if getattr(self.regions, name)[1] > box.lz_m * (1 + 1e-12):
                raise InputError(f"regions.{name}", getattr(self.regions, name), f"must lie inside [0, {box.lz_m:g}] m")

    def _check_inoculum_fits(self) -> None:
        """The random cells' volume must stay below random close packing (64 %) of the slab
        their spheres occupy: the box's x-y area times the region's height plus a diameter."""
        count = self.inoculum.count
        if not count:
            return
        diameter = self.cells.initial_diameter_m
        low, high = self.inoculum.region_z_m
        height = min(high - low + diameter, self.box.lz_m)
        room = RANDOM_CLOSE_PACKING * self.box.lx_m * self.box.ly_m * height
        cell_volume = math.pi / 6.0 * diameter**3
        fits = int(room / cell_volume)
        if count > fits:
            raise InputError(
                "inoculum.count", count,
                f"must be <= {fits}: more cells of {diameter:g} m cannot fit the region "
                f"{self.box.lx_m:g} x {self.box.ly_m:g} m x z in [{low:g}, {high:g}] m (64 % packing)",
            )

    @property
    def grid_spacing_m(self) -> float:
        return self.box.lx_m / self.grid.shape[0]


def scenario_from_mapping(table: dict[str, Any]) -> Scenario:
    """Build a Scenario from a parsed TOML document."""
    table = dict(table)
    nutrients = table.pop("nutrients", None)
    if nutrients is not None and not isinstance(nutrients, dict):
        raise InputError("nutrients", nutrients, "must be a table [nutrients] of fields")
    nutrients = build(NutrientParams, nutrients, "nutrients")
    scenario = build(Scenario, table, "scenario")
    return dataclasses.replace(scenario, nutrients=nutrients)


def scenario_from_json(text: str) -> Scenario:
    """Inverse of :func:`porofilm.sim.checkpoint.scenario_to_json`."""
    import json

    table = json.loads(text)
    if table.get("nutrients") is None:  # a run driven by a nutrient field given in code
        table.pop("nutrients", None)
        return dataclasses.replace(build(Scenario, table, "scenario"), nutrients=None)
    return scenario_from_mapping(table)


def named_scenarios() -> list[str]:
    """Names of the scenarios shipped with porofilm."""
    folder = resources.files("porofilm") / "scenarios"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A named scenario (see :func:`named_scenarios`) or a TOML file."""
    text = str(name_or_path)
    if text in named_scenarios():
        path = Path(str(resources.files("porofilm") / "scenarios" / f"{text}.toml"))
    else:
        path = Path(text)
        if not path.suffix == ".toml" or not path.exists():
            raise InputError(
                "scenario", text, f"must be a TOML file or one of: {', '.join(named_scenarios())}"
            )
    table = read_toml(path)
    if not table:
        raise InputError(
            "scenario", text,
            "is an empty TOML document: name one of the scenarios "
            f"({', '.join(named_scenarios())}) or set at least name, steps and the [box] and [inoculum] tables",
        )
    return scenario_from_mapping(table)
