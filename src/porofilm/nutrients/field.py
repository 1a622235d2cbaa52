"""The nutrient field seen by the simulator: one interface for every mode.

``make_nutrient_field`` builds a :class:`NutrientField` for ``NutrientParams.mode``; the
simulator calls :meth:`NutrientField.update` once per biology step, before growth, and reads
``substrate`` and ``oxygen`` (kg/m^3, shape grid.shape, axis 0 = x, axis 2 = z).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from porofilm.errors import InputError
from porofilm.nutrients.explicit_kernel import pseudo_time_iteration
from porofilm.nutrients.grid import NutrientGrid
from porofilm.nutrients.params import NutrientParams
from porofilm.nutrients.reaction import reaction_terms, saturation
from porofilm.nutrients.steady import StructuredOperator, solve_nutrient
from porofilm.nutrients.vti import write_image_data
from porofilm.params import MonodParams

_MAX_BLOCK_SWEEPS = 30


def _single_threaded_blas():
    # BLAS threads spinning on short vectors cost milliseconds per dot on a busy machine
    return threadpool_limits(limits=1, user_api="blas")


@dataclass(frozen=True)
class NutrientReport:
    """What one biology-step nutrient update did (SI units).

    ``iterations``: pseudo-time sweeps (nufeb) or Newton steps over both nutrients (steady);
    ``residual``: max |dc/c| of the last sweep (nufeb) or ||min(d c, G)|| / ||b|| (steady);
    fluxes in through the top face and consumption over the box in kg/s; means in kg/m^3
    over the cells that carry nutrient (all cells unless solid blocks diffusion).
    """

    mode: str
    iterations: int
    converged: bool
    residual: float
    substrate_flux_in_kg_s: float
    substrate_consumption_kg_s: float
    oxygen_flux_in_kg_s: float
    oxygen_consumption_kg_s: float
    mean_substrate: float
    mean_oxygen: float
    linear_iterations: int = 0

    @property
    def substrate_imbalance(self) -> float:
        """(flux in - consumption) / max(flux in, consumption); 0 when both vanish."""
        return _imbalance(self.substrate_flux_in_kg_s, self.substrate_consumption_kg_s)

    @property
    def oxygen_imbalance(self) -> float:
        """(flux in - consumption) / max(flux in, consumption); 0 when both vanish."""
        return _imbalance(self.oxygen_flux_in_kg_s, self.oxygen_consumption_kg_s)


def _imbalance(flux_in: float, consumption: float) -> float:
    scale = max(abs(flux_in), abs(consumption))
    return 0.0 if scale == 0.0 else (flux_in - consumption) / scale


class NutrientField(ABC):
    """Substrate and oxygen on a :class:`NutrientGrid`, persistent across biology steps."""

    def __init__(self, params: NutrientParams, grid: NutrientGrid, monod: MonodParams,
                 solid: np.ndarray | None):
        self.params = params
        self.grid = grid
        self.monod = monod
        self.solid = np.zeros(grid.shape, dtype=bool) if solid is None else solid.copy()
        self._conc = np.empty((2,) + grid.shape, dtype=np.float64)
        self._conc[0] = params.initial_substrate_kg_m3
        self._conc[1] = params.initial_oxygen_kg_m3
        self._averaged = ~self.solid

    @property
    def substrate(self) -> np.ndarray:
        """Substrate S (kg/m^3), float64, shape grid.shape, C order."""
        return self._conc[0]

    @property
    def oxygen(self) -> np.ndarray:
        """Oxygen O (kg/m^3), float64, shape grid.shape, C order."""
        return self._conc[1]

    @property
    def mean_substrate(self) -> float:
        return float(self._conc[0][self._averaged].mean())

    @property
    def mean_oxygen(self) -> float:
        return float(self._conc[1][self._averaged].mean())

    def update(self, het_density_kg_m3: np.ndarray, biomass_present: np.ndarray) -> NutrientReport:
        """Advance the fields for one biology step; called before growth.

        het_density_kg_m3: HET mass per grid-cell volume (kg/m^3), shape grid.shape.
        biomass_present: bool, shape grid.shape, True where a cell holds any particle.
        """
        het = np.ascontiguousarray(het_density_kg_m3, dtype=np.float64)
        present = np.ascontiguousarray(biomass_present, dtype=bool)
        if het.shape != self.grid.shape:
            raise InputError("nutrients.het_density_kg_m3.shape", het.shape, f"must be {self.grid.shape}")
        if present.shape != self.grid.shape:
            raise InputError("nutrients.biomass_present.shape", present.shape, f"must be {self.grid.shape}")
        if not np.all(np.isfinite(het)) or het.min(initial=0.0) < 0:
            raise InputError("nutrients.het_density_kg_m3", "array", "must be finite and >= 0 kg/m^3")
        return self._update(het, present)

    @abstractmethod
    def _update(self, het: np.ndarray, present: np.ndarray) -> NutrientReport: ...

    def state(self) -> dict[str, np.ndarray]:
        """Copies of every array needed to resume bit-for-bit."""
        return {"substrate": self._conc[0].copy(), "oxygen": self._conc[1].copy()}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Load what :meth:`state` returned (of a field with the same grid and mode)."""
        for name, index in (("substrate", 0), ("oxygen", 1)):
            values = np.asarray(state[name], dtype=np.float64)
            if values.shape != self.grid.shape:
                raise InputError(f"nutrients.state.{name}.shape", values.shape, f"must be {self.grid.shape}")
            self._conc[index] = values

    def write_vtk(self, path: str | Path) -> Path:
        """Write S, O (kg/m^3) and the solid mask as cell data of a .vti file."""
        return write_image_data(
            path,
            self.grid.spacing_m,
            {"substrate": self._conc[0], "oxygen": self._conc[1], "solid": self.solid},
        )

    def _reaction(self, het: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return reaction_terms(self._conc[0], self._conc[1], het, self.monod)

    def _report(self, iterations, converged, residual, flux_in, consumption, linear=0) -> NutrientReport:
        return NutrientReport(
            mode=self.params.mode,
            iterations=int(iterations),
            converged=bool(converged),
            residual=float(residual),
            substrate_flux_in_kg_s=float(flux_in[0]),
            substrate_consumption_kg_s=float(consumption[0]),
            oxygen_flux_in_kg_s=float(flux_in[1]),
            oxygen_consumption_kg_s=float(consumption[1]),
            mean_substrate=self.mean_substrate,
            mean_oxygen=self.mean_oxygen,
            linear_iterations=int(linear),
        )


class NufebNutrientField(NutrientField):
    """NUFEB v1's explicit pseudo-time iteration; solid does not block diffusion."""

    def __init__(self, params, grid, monod, solid):
        super().__init__(params, grid, monod, solid)
        nx, ny, nz = grid.shape
        self._padded = np.empty((2, nx + 2, ny + 2, nz + 2), dtype=np.float64)
        self._padded[0] = params.bulk_substrate_kg_m3
        self._padded[1] = params.bulk_oxygen_kg_m3
        self._averaged = np.ones(grid.shape, dtype=bool)

    def _update(self, het, present):
        p = self.params
        m = self.monod
        factor = np.where(present, p.biomass_diffusion_factor, 1.0)
        diffusion = np.stack([p.diffusion_substrate_m2_s * factor, p.diffusion_oxygen_m2_s * factor])
        sweeps, converged, change = pseudo_time_iteration(
            self._conc, self._padded, het, diffusion, np.array(p.bulk_kg_m3),
            self.grid.spacing_m, p.pseudo_time_step_s, p.tolerance, p.floor_kg_m3,
            p.max_iterations, m.mu_max_per_s, m.ks_substrate_kg_m3, m.ks_oxygen_kg_m3,
            m.substrate_per_growth, m.oxygen_per_growth, m.maintenance_per_s,
        )
        h = self.grid.spacing_m
        bulk = np.array(p.bulk_kg_m3)[:, None, None]
        flux_in = (2.0 * diffusion[:, :, :, -1] * h * (bulk - self._conc[:, :, :, -1])).sum(axis=(1, 2))
        r_s, r_o = self._reaction(het)
        consumption = -self.grid.cell_volume_m3 * np.array([r_s.sum(), r_o.sum()])
        return self._report(sweeps, converged.all(), change.max(), flux_in, consumption)

    def state(self):
        state = super().state()
        state["ghosts"] = self._padded.copy()
        return state

    def restore(self, state):
        super().restore(state)
        ghosts = np.asarray(state["ghosts"], dtype=np.float64)
        if ghosts.shape != self._padded.shape:
            raise InputError("nutrients.state.ghosts.shape", ghosts.shape, f"must be {self._padded.shape}")
        self._padded[...] = ghosts


class SteadyNutrientField(NutrientField):
    """Quasi-steady D lap c + R(c) = 0 each step, warm-started from the previous field."""

    def __init__(self, params, grid, monod, solid):
        super().__init__(params, grid, monod, solid)
        if not params.solid_blocks:
            self._averaged = np.ones(grid.shape, dtype=bool)
        self._operator = StructuredOperator(grid, self._averaged)
        self._fill_solid()

    def _update(self, het, present):
        with _single_threaded_blas():
            return self._solve(het, present)

    def _solve(self, het, present):
        p = self.params
        m = self.monod
        op = self._operator
        if p.steady_biomass_diffusion:
            op.set_cell_factor(np.where(present, p.biomass_diffusion_factor, 1.0))
        fluid = self._averaged
        x = np.where(fluid, het, 0.0)
        s = np.where(fluid, self._conc[0], 0.0)
        o = np.where(fluid, self._conc[1], 0.0)
        newton = linear = 0
        outcome_s = outcome_o = None
        for _ in range(_MAX_BLOCK_SWEEPS):
            cap_s = m.substrate_per_growth * m.mu_max_per_s * saturation(o, m.ks_oxygen_kg_m3) * x
            outcome_s = solve_nutrient(op, s, p.diffusion_substrate_m2_s, p.bulk_substrate_kg_m3, cap_s,
                                       m.ks_substrate_kg_m3, p.steady_relative_residual,
                                       p.steady_max_newton_iterations)
            cap_o = (m.oxygen_per_growth * m.mu_max_per_s * saturation(s, m.ks_substrate_kg_m3)
                     + m.maintenance_per_s) * x
            outcome_o = solve_nutrient(op, o, p.diffusion_oxygen_m2_s, p.bulk_oxygen_kg_m3, cap_o,
                                       m.ks_oxygen_kg_m3, p.steady_relative_residual,
                                       p.steady_max_newton_iterations)
            newton += outcome_s.newton_iterations + outcome_o.newton_iterations
            linear += outcome_s.linear_iterations + outcome_o.linear_iterations
            if outcome_s.newton_iterations == 0 and outcome_o.newton_iterations == 0:
                break
        self._conc[0][fluid] = s[fluid]
        self._conc[1][fluid] = o[fluid]
        self._fill_solid()
        flux_in, consumption = self._balance(s, o, cap_s, cap_o)
        converged = outcome_s.converged and outcome_o.converged
        residual = max(outcome_s.residual, outcome_o.residual)
        return self._report(newton, converged, residual, flux_in, consumption, linear)

    def _balance(self, s, o, cap_s, cap_o):
        """Top-face inflow and total uptake (kg/s) of the solved fields (grid.shape)."""
        op = self._operator
        p = self.params
        m = self.monod
        h = self.grid.spacing_m
        volume = self.grid.cell_volume_m3
        fluid = self._averaged
        flux_in = []
        consumption = []
        for c, d, bulk, cap, ks in ((s, p.diffusion_substrate_m2_s, p.bulk_substrate_kg_m3, cap_s,
                                     m.ks_substrate_kg_m3),
                                    (o, p.diffusion_oxygen_m2_s, p.bulk_oxygen_kg_m3, cap_o,
                                     m.ks_oxygen_kg_m3)):
            top = fluid[:, :, -1]
            flux_in.append(float((2.0 * d * op.top_factor * h * (bulk - c[:, :, -1]))[top].sum()))
            inflow = -d * op.apply(c)
            inflow[:, :, -1] += d * bulk * op.top_weight
            uptake = np.where(c > 0, cap * saturation(c, ks), np.clip(inflow, 0.0, cap))
            consumption.append(float(uptake[fluid].sum() * volume))
        return flux_in, consumption

    def restore(self, state):
        super().restore(state)
        self._fill_solid()

    def _fill_solid(self) -> None:
        """Give each blocked cell the mean of its fluid face neighbours (0 if it has none)."""
        blocked = ~self._averaged
        if not blocked.any():
            return
        fluid = self._averaged.astype(np.float64)
        for n in range(2):
            c = np.where(self._averaged, self._conc[n], 0.0)
            total = np.zeros_like(c)
            count = np.zeros_like(c)
            for axis in (0, 1):
                for shift in (1, -1):
                    total += np.roll(c, shift, axis=axis)
                    count += np.roll(fluid, shift, axis=axis)
            total[:, :, 1:] += c[:, :, :-1]
            count[:, :, 1:] += fluid[:, :, :-1]
            total[:, :, :-1] += c[:, :, 1:]
            count[:, :, :-1] += fluid[:, :, 1:]
            filled = np.divide(total, count, out=np.zeros_like(total), where=count > 0)
            self._conc[n][blocked] = filled[blocked]


class FixedNutrientField(NutrientField):
    """Fields that never change: ``uniform`` (bulk everywhere) or ``linear`` in z.

    With no transport modelled, the supply is taken to match uptake: the report's flux in
    equals the consumption that the fixed field implies.
    """

    def __init__(self, params, grid, monod, solid):
        super().__init__(params, grid, monod, solid)
        if params.mode == "uniform":
            profile = np.ones(grid.shape[2])
        else:
            z_centre = (np.arange(grid.shape[2]) + 0.5) / grid.shape[2]
            r = params.linear_bottom_ratio
            profile = r + (1.0 - r) * z_centre
        self._conc[0] = params.bulk_substrate_kg_m3 * profile[None, None, :]
        self._conc[1] = params.bulk_oxygen_kg_m3 * profile[None, None, :]

    def _update(self, het, present):
        r_s, r_o = self._reaction(het)
        consumption = -self.grid.cell_volume_m3 * np.array([r_s.sum(), r_o.sum()])
        return self._report(0, True, 0.0, consumption, consumption)


_FIELDS = {"nufeb": NufebNutrientField, "steady": SteadyNutrientField,
           "uniform": FixedNutrientField, "linear": FixedNutrientField}


def make_nutrient_field(params: NutrientParams, grid: NutrientGrid, monod: MonodParams,
                        solid: np.ndarray | None = None) -> NutrientField:
    """The field for ``params.mode``. ``solid``: bool (grid.shape), True = scaffold solid."""
    if solid is not None:
        solid = np.asarray(solid)
        if solid.shape != grid.shape or solid.dtype != np.bool_:
            raise InputError("nutrients.solid", f"{solid.dtype}{solid.shape}",
                             f"must be a bool array of shape {grid.shape}")
        if params.mode == "steady" and params.solid_blocks and solid.all():
            raise InputError("nutrients.solid", "all solid", "must leave at least one fluid cell")
    if params.mode == "nufeb":
        # explicit 7-point diffusion is stable only for tau <= h^2 / (6 D)
        limit = grid.spacing_m**2 / (6.0 * max(params.diffusion_m2_s))
        if params.pseudo_time_step_s > limit:
            raise InputError("nutrients.pseudo_time_step_s", params.pseudo_time_step_s,
                             f"must be <= h^2/(6 D) = {limit:.3g} s on this grid (explicit stability)")
    return _FIELDS[params.mode](params, grid, monod, solid)
