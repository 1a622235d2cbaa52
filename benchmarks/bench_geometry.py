"""Cost of one signed distance + gradient evaluation per point, per scaffold family.

Prints the median over repeats of ns per point (single thread, the way the simulator's
per-particle force kernel calls it) for points spread over the whole box and for points
inside the material region, and the ratio to a baseline measured in the same process:
one particle's Hookean contact force against 12 neighbours (a cell-cell force evaluation).

    PYTHONPATH=src python benchmarks/bench_geometry.py [--points 200000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from numba import njit

from porofilm.geometry import make_scaffold
from porofilm.geometry.custom import VoxelScaffold
from porofilm.geometry.kernels import CODE_GRID, analytic_sdf_and_gradient_serial, sdf_and_gradient_many


@njit(cache=True)
def contact_forces(pos, radius, neighbours, k_n, force):
    """Baseline: normal Hookean contact of every particle with its listed neighbours."""
    n, m = neighbours.shape
    for i in range(n):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        for jj in range(m):
            j = neighbours[i, jj]
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            dz = pos[i, 2] - pos[j, 2]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            overlap = radius[i] + radius[j] - d
            if overlap > 0.0 and d > 0.0:
                f = k_n * overlap / d
                fx += f * dx
                fy += f * dy
                fz += f * dz
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz


def _median_ns(fn, n, repeats):
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e9 * float(np.median(times)) / n


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--points", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    numba.set_num_threads(1)
    rng = np.random.default_rng(0)
    n = args.points

    # baseline: particles sorted along z so that neighbours sit close in memory
    pos = np.sort(rng.uniform(0, 50e-6, (n, 3)), axis=0)
    neighbours = np.clip(np.arange(n)[:, None] + rng.integers(-40, 40, (n, 12)), 0, n - 1)
    radius = np.full(n, 0.5e-6)
    force = np.empty((n, 3))
    base = _median_ns(lambda: contact_forces(pos, radius, neighbours, 1e-4, force), n, args.repeats)
    print(f"baseline: contact force, 12 neighbours      {base:7.1f} ns per particle")

    box = rng.uniform(0, 1, (n, 3)) * 50e-6
    material = box.copy()
    material[:, 2] = rng.uniform(12.5e-6, 37.5e-6, n)
    cases = [
        ("membrane N=10 D=0.5", make_scaffold("membrane", 10, 0.5)),
        ("lattice  N=5  D=0.3", make_scaffold("lattice", 5, 0.3)),
        ("spheres  N=7  D=1.1", make_scaffold("spheres", 7, 1.1)),
        ("spheres  N=15 D=0.8", make_scaffold("spheres", 15, 0.8)),
    ]
    solid = np.zeros((100, 100, 100), dtype=bool)
    solid[:, :, 25:75] = make_scaffold("spheres", 7, 1.1).solid_mask((100, 100, 100), 0.5e-6)[:, :, 25:75]
    cases.append(("voxel grid 100^3 (trilinear)", VoxelScaffold.from_array(solid, 0.5e-6)))
    print("ns per point; 'full': sdf_and_gradient (grid arrays passed), 'analytic':")
    print("analytic_sdf_and_gradient (no grid arrays); points uniform in the box / in the material")
    print("/ in the fluid within 2 um of the solid (where cells touch the scaffold)")
    print(f"{'scaffold':30s} {'full box':>9s} {'full mat':>9s} {'full near':>10s} {'analytic mat':>13s}"
          f" {'analytic near':>14s} {'near/baseline':>14s}")
    for name, sc in cases:
        spec = sc.kernel_spec()
        args_k = (spec.code, spec.params, spec.grid, spec.grid_origin_m, spec.grid_spacing_m)
        t_box = _median_ns(lambda a=args_k: sdf_and_gradient_many(*a, box), n, args.repeats)
        t_mat = _median_ns(lambda a=args_k: sdf_and_gradient_many(*a, material), n, args.repeats)
        s_box = sc.sdf(box)
        near = box[(s_box > 0) & (s_box < 2e-6)]
        near = np.ascontiguousarray(near[np.argsort(near[:, 2] // 1e-6, kind="stable")])
        t_near = _median_ns(lambda a=args_k: sdf_and_gradient_many(*a, near), len(near), args.repeats)
        if spec.code == CODE_GRID:
            t_an = t_an_near = float("nan")
        else:
            t_an = _median_ns(lambda c=spec.code, p=spec.params: analytic_sdf_and_gradient_serial(c, p, material),
                              n, args.repeats)
            t_an_near = _median_ns(lambda c=spec.code, p=spec.params: analytic_sdf_and_gradient_serial(c, p, near),
                                   len(near), args.repeats)
        best_near = t_near if np.isnan(t_an_near) else t_an_near
        print(f"{name:30s} {t_box:9.1f} {t_mat:9.1f} {t_near:10.1f} {t_an:13.1f} {t_an_near:14.1f}"
              f" {best_near / base:14.2f}")


if __name__ == "__main__":
    main()
