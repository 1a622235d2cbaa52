"""A Matern 5/2 kernel whose distances are computed from coordinate differences.

GPyTorch's kernels form squared distances as |a|^2 + |b|^2 - 2 a.b, which loses about half
the digits for nearby points; here r = |(x - x') / l| is computed from the differences, so
posteriors agree with a direct evaluation of the formulas to ~1e-12.

k(x, x') = (1 + sqrt(5) r + 5 r^2 / 3) exp(-sqrt(5) r)   (Rasmussen & Williams 2006, eq. 4.17)
"""

from __future__ import annotations

import math

import torch
from gpytorch.kernels import Kernel

SQRT5 = math.sqrt(5.0)


def matern52(x1: torch.Tensor, x2: torch.Tensor, lengthscale: torch.Tensor, diag: bool = False) -> torch.Tensor:
    """Matern 5/2 correlations of x1 (..., n, d) and x2 (..., m, d): (..., n, m), or (..., n) if diag.

    lengthscale: (d,), (1, d) or a single value.
    """
    z1 = x1.div(lengthscale)
    z2 = x2.div(lengthscale)
    if diag:
        squared = (z1 - z2).pow(2).sum(-1)
    else:
        squared = (z1.unsqueeze(-2) - z2.unsqueeze(-3)).pow(2).sum(-1)
    r = squared.clamp_min(1e-300).sqrt()
    return (1.0 + SQRT5 * r + (5.0 / 3.0) * r.pow(2)) * torch.exp(-SQRT5 * r)


class Matern52Kernel(Kernel):
    """Matern nu = 5/2 with one length scale per input (ard_num_dims) or a shared one.

    Inputs x1 of shape (..., n, d) and x2 of shape (..., m, d); output (..., n, m)
    (or (..., n) with ``diag=True``).
    """

    has_lengthscale = True

    def forward(self, x1: torch.Tensor, x2: torch.Tensor, diag: bool = False, **params) -> torch.Tensor:
        return matern52(x1, x2, self.lengthscale, diag=diag)
