"""Maximizing an acquisition over a mixed integer-continuous box, integers enumerated.

Every combination of the integer inputs is scored on a common quasi-random set of
continuous points, and on small Gaussian perturbations of the incumbents (the best designs so
far, where the next good design most often lies once the model is confident). The best point
of every combination, the best points overall and the best perturbation of each incumbent
start a batched L-BFGS-B search over the continuous inputs only, the integer inputs held
fixed. The integer inputs therefore only ever take admissible values and none is missed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import torch
from scipy.optimize import minimize
from scipy.stats import qmc

AcquisitionCallable = Callable[[torch.Tensor], torch.Tensor]
"""x of shape (b, 1, d) -> values of shape (b,)."""
FeasibleCallable = Callable[[torch.Tensor], torch.Tensor]
"""x of shape (c, d) -> (c,) booleans, False where a point must not be proposed."""

_CHUNK = 2048
# The joint search over all starts stops early (loose tolerances: it only has to find the
# right basin); the winner is then polished alone to full precision.
SEARCH_OPTIONS = {"maxiter": 100, "ftol": 1e-6, "gtol": 1e-4}
POLISH_OPTIONS = {"maxiter": 200, "ftol": 1e-15, "gtol": 1e-10}


def _evaluate(acquisition: AcquisitionCallable, x: torch.Tensor) -> torch.Tensor:
    with torch.no_grad():
        return torch.cat([acquisition(chunk.unsqueeze(-2)) for chunk in x.split(_CHUNK)])


def maximize_mixed(
    acquisition: AcquisitionCallable,
    bounds: torch.Tensor,
    integer_columns: Sequence[int],
    integer_grid: torch.Tensor,
    raw_samples: int = 2048,
    n_restarts: int = 10,
    seed: int = 0,
    exclude: torch.Tensor | None = None,
    exclude_tol: float = 1e-6,
    incumbents: torch.Tensor | None = None,
    around_samples: int = 64,
    around_scale: float = 0.02,
    feasible: FeasibleCallable | None = None,
) -> tuple[torch.Tensor, float]:
    """The maximizer of ``acquisition`` and its value.

    bounds: (2, d) lower and upper bounds of every input (the integer columns' bounds unused).
    integer_columns: the columns holding integer inputs, k of them.
    integer_grid: every admissible combination of their values, shape (m, k) (k may be 0).
    raw_samples: quasi-random continuous points in all, spread over the m combinations (at
        least 16 per combination).
    n_restarts: gradient searches started from the best raw points (besides one per
        combination and one per incumbent).
    exclude: points (e, d) the answer must not coincide with (to within ``exclude_tol`` in
        every coordinate), e.g. pending evaluations; the best other point is returned.
    incumbents: points (s, d) with admissible integer values, e.g. the best observed designs;
        ``around_samples`` perturbations of each (standard deviation ``around_scale`` times
        each continuous input's range) are scored too.
    feasible: which points may be proposed; the others are never chosen, never start a
        gradient search, and a search that ends on one keeps its start.
    Returns x of shape (d,) and the acquisition value there.
    Raises InfeasibleError when no point scored is feasible.
    """
    dtype = bounds.dtype
    d = bounds.shape[-1]
    int_cols = list(integer_columns)
    cont_cols = [c for c in range(d) if c not in int_cols]
    m = integer_grid.shape[0]
    lower, upper = bounds[0, cont_cols], bounds[1, cont_cols]

    if cont_cols:
        per_combination = max(16, -(-raw_samples // m))
        sobol = qmc.Sobol(len(cont_cols), scramble=True, seed=seed).random(per_combination)
        cont = lower + torch.as_tensor(sobol, dtype=dtype) * (upper - lower)
    else:
        cont = torch.zeros(1, 0, dtype=dtype)
    n_raw = cont.shape[0]
    x_raw = torch.empty(m * n_raw, d, dtype=dtype)
    x_raw[:, cont_cols] = cont.repeat(m, 1)
    if int_cols:
        x_raw[:, int_cols] = integer_grid.to(dtype).repeat_interleave(n_raw, dim=0)
    n_grid = x_raw.shape[0]
    n_inc = 0 if incumbents is None or not cont_cols else incumbents.shape[0]
    if n_inc:
        generator = torch.Generator().manual_seed(int(seed) % (1 << 62))
        around = incumbents.to(dtype).repeat_interleave(around_samples, dim=0)
        noise = torch.randn(around.shape[0], len(cont_cols), generator=generator, dtype=dtype)
        around[:, cont_cols] = torch.clamp(around[:, cont_cols] + noise * around_scale * (upper - lower), lower, upper)
        x_raw = torch.cat([x_raw, around])
    values = _masked(_evaluate(acquisition, x_raw), x_raw, feasible)

    if cont_cols:
        finite = torch.nan_to_num(values, nan=-torch.inf)
        per_combo = finite[:n_grid].reshape(m, n_raw)
        starts_idx = set((per_combo.argmax(dim=1) + torch.arange(m) * n_raw).tolist())
        starts_idx.update(finite.topk(min(n_restarts, finite.numel())).indices.tolist())
        if n_inc:
            per_incumbent = finite[n_grid:].reshape(n_inc, around_samples)
            starts_idx.update((per_incumbent.argmax(dim=1) + n_grid + torch.arange(n_inc) * around_samples).tolist())
        if feasible is not None:  # an infeasible start would only be searched to be thrown away
            starts_idx = {i for i in starts_idx if bool(torch.isfinite(finite[i]))} or {int(finite.argmax())}
        starts = x_raw[sorted(starts_idx)]
        refined = _refine(acquisition, starts, cont_cols, lower, upper)
        candidates = torch.cat([x_raw, refined])
        values = torch.cat([values, _masked(_evaluate(acquisition, refined), refined, feasible)])
    else:
        candidates = x_raw

    values = torch.nan_to_num(values, nan=-torch.inf).masked_fill(_excluded(candidates, exclude, exclude_tol), -torch.inf)
    best = int(values.argmax())
    x, value = candidates[best].clone(), float(values[best])
    if feasible is not None and not bool(feasible(x.unsqueeze(0))[0]):
        raise InfeasibleError(f"none of the {candidates.shape[0]} points scored is a feasible design")
    if cont_cols and math.isfinite(value):
        polished = _refine(acquisition, x.unsqueeze(0), cont_cols, lower, upper, POLISH_OPTIONS)
        polished_value = float(_masked(_evaluate(acquisition, polished), polished, feasible)[0])
        if polished_value > value and not bool(_excluded(polished, exclude, exclude_tol)[0]):
            x, value = polished[0], polished_value
    return x, value


class InfeasibleError(ValueError):
    """No feasible point was found among those scored."""


def _masked(values: torch.Tensor, x: torch.Tensor, feasible: FeasibleCallable | None) -> torch.Tensor:
    """``values`` (c,) with -inf where ``feasible`` rejects the point of ``x`` (c, d)."""
    if feasible is None:
        return values
    return values.masked_fill(~torch.as_tensor(feasible(x), dtype=torch.bool).reshape(-1), -torch.inf)


def _excluded(candidates: torch.Tensor, exclude: torch.Tensor | None, tol: float) -> torch.Tensor:
    """Which of the candidates (c, d) coincide with a point of ``exclude`` (e, d): (c,) booleans."""
    if exclude is None or not exclude.numel():
        return torch.zeros(candidates.shape[0], dtype=torch.bool)
    return (candidates.unsqueeze(1) - exclude.to(candidates.dtype).unsqueeze(0)).abs().le(tol).all(-1).any(-1)


def _refine(
    acquisition: AcquisitionCallable,
    starts: torch.Tensor,
    cont_cols: list[int],
    lower: torch.Tensor,
    upper: torch.Tensor,
    options: dict | None = None,
) -> torch.Tensor:
    """Batched L-BFGS-B over the continuous columns of ``starts`` (b, d); others fixed."""
    b = starts.shape[0]
    nc = len(cont_cols)
    fixed = starts.clone()

    def assemble(z: np.ndarray) -> torch.Tensor:
        x = fixed.clone()
        x[:, cont_cols] = torch.as_tensor(z, dtype=starts.dtype).reshape(b, nc)
        return x

    def value_and_grad(z: np.ndarray) -> tuple[float, np.ndarray]:
        zt = torch.as_tensor(z, dtype=starts.dtype).reshape(b, nc).requires_grad_(True)
        x = fixed.clone()
        x[:, cont_cols] = zt
        values = acquisition(x.unsqueeze(-2))
        total = -torch.nan_to_num(values, nan=0.0, neginf=-1e30).sum()
        (grad,) = torch.autograd.grad(total, zt)
        return float(total.detach()), grad.reshape(-1).numpy().astype(float)

    z0 = starts[:, cont_cols].reshape(-1).numpy()
    box = list(zip(lower.repeat(b).tolist(), upper.repeat(b).tolist(), strict=True))
    result = minimize(value_and_grad, z0, jac=True, method="L-BFGS-B", bounds=box, options=options or SEARCH_OPTIONS)
    return assemble(np.clip(result.x, [lo for lo, _ in box], [hi for _, hi in box]))
