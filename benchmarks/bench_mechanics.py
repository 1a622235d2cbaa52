"""Mechanics throughput: the force + integrate step on dense random packings.

For N = 1e4, 1e5 and 1e6 particles (diameters 0.8-1.36 um, packing fraction ~0.5, x/y periodic
with walls in z) this times one full porofilm step (half kick, drift, the neighbour-list rebuild
amortized at the rate the run loop needs it, all forces, half kick) and the same step written
with NumPy and scipy's cKDTree, in the same process. It prints particle-steps per wall second,
per CPU second (the process's CPU time, which includes threads spinning while they wait) and
with one thread, the ratio to the NumPy version, the CPU cost per particle relative to the
smallest N (linearity) and the peak memory per particle. Each porofilm figure is the median
of consecutive 20-step trials (5, or 3 at 10^6; the machine is shared and noisy).

    python benchmarks/bench_mechanics.py [N ...]
"""

from __future__ import annotations

import statistics
import sys
import time
import tracemalloc

import numba
import numpy as np
from scipy.spatial import cKDTree

from porofilm.scenario import BoxSpec, GridSpec, InoculumSpec, RegionsSpec, Scenario
from porofilm.sim.kernels import integrate
from porofilm.sim.mechanics import Mechanics
from porofilm.sim.state import ParticleState

PACKING_FRACTION = 0.5
DENSITY = 150.0


def dense_packing(n: int, seed: int = 0) -> tuple[Scenario, ParticleState]:
    rng = np.random.default_rng(seed)
    diameters = rng.uniform(0.8e-6, 1.36e-6, n)
    volume = np.sum(np.pi / 6 * diameters**3) / PACKING_FRACTION
    side = volume ** (1 / 3)
    scenario = Scenario(
        name="bench", steps=1, box=BoxSpec(side, side, side), nutrients=None, grid=GridSpec((1, 1, 1)),
        inoculum=InoculumSpec(count=1, region_z_m=(0.0, side / 2)),
        regions=RegionsSpec((0, side / 4), (side / 4, side / 2), (side / 2, side)),
    )
    state = ParticleState.empty(n)
    radius = diameters / 2
    positions = rng.uniform(0, 1, (n, 3)) * side
    positions[:, 2] = np.clip(positions[:, 2], radius, side - radius)
    state.add(positions, radius=radius, mass=DENSITY * np.pi / 6 * diameters**3)
    state.outer_radius[:n] = radius * 1.15
    state.eps_mass[:n] = 30.0 * 4 / 3 * np.pi * (state.outer_radius[:n] ** 3 - radius**3)
    return scenario, state


def porofilm_step_seconds(
    scenario: Scenario, state: ParticleState, steps: int, trials: int = 3
) -> tuple[float, float, float]:
    """(wall seconds per step, process CPU seconds per step, neighbour-list builds per step).

    ``trials`` consecutive runs of ``steps`` steps each; each figure is the median over the
    trials of that trial's mean (a mean over steps, so that the list rebuilds are amortized).
    """
    mechanics = Mechanics(scenario)
    mechanics.rebuild(state)
    mechanics.compute_forces(state, update_history=True)
    integration = scenario.integration
    walls, cpus, rates = [], [], []
    for _ in range(trials):
        builds_before = mechanics.builds
        cpu_start = time.process_time()
        wall_start = time.perf_counter()
        for _ in range(steps):
            mechanics.kick_drift(state, 5.0, integration.dt_s, integration.speed_limit_m_s)
            if mechanics.needs_rebuild(state):
                mechanics.rebuild(state)
            mechanics.compute_forces(state, update_history=True)
            integrate.half_kick(state.velocities, state.forces, state.mass, state.count, 5.0, integration.speed_limit_m_s)
        walls.append((time.perf_counter() - wall_start) / steps)
        cpus.append((time.process_time() - cpu_start) / steps)
        rates.append((mechanics.builds - builds_before) / steps)
    return statistics.median(walls), statistics.median(cpus), statistics.median(rates)


def numpy_step_seconds(scenario: Scenario, state: ParticleState, steps: int) -> float:
    """The same physics (contact, adhesion, walls, drag, capped Verlet) with NumPy + cKDTree."""
    n = state.count
    x = state.positions[:n].copy()
    v = np.zeros((n, 3))
    r = state.radius[:n].copy()
    R = state.outer_radius[:n].copy()
    m = state.mass[:n].copy()
    e = state.eps_mass[:n].copy()
    box = np.array(scenario.box.lengths)
    p = scenario.mechanics
    limit = scenario.integration.speed_limit_m_s
    times = []
    f = np.zeros((n, 3))
    for _ in range(steps):
        start = time.perf_counter()
        v += 5.0 * f / m[:, None]
        speed = np.linalg.norm(v, axis=1)
        v *= np.minimum(1.0, limit / np.maximum(speed, 1e-300))[:, None]
        x += 10.0 * v
        x[:, :2] %= box[:2]
        tree = cKDTree(np.column_stack([x[:, :2], x[:, 2]]), boxsize=[box[0], box[1], box[2] * 4])
        pairs = tree.query_pairs(2 * r.max() + p.neighbour_skin_m, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        d = x[i] - x[j]
        d[:, :2] -= box[:2] * np.round(d[:, :2] / box[:2])
        dist = np.linalg.norm(d, axis=1)
        n_ij = d / dist[:, None]
        radsum = r[i] + r[j]
        outer = R[i] + R[j]
        vn = np.einsum("ij,ij->i", v[i] - v[j], n_ij)
        meff = m[i] * m[j] / (m[i] + m[j])
        contact = np.where(dist < radsum, p.contact_stiffness_n_m * (radsum - dist) - meff * p.contact_damping_per_s * vn, 0.0)
        adhesive = (dist > outer) & (dist < 2 * outer) & (dist < radsum + p.neighbour_skin_m)
        adhesion = np.where(adhesive, -(e[i] + e[j]) * p.adhesion_stiffness_per_s2 * (dist - outer), 0.0)
        pair = (contact + adhesion)[:, None] * n_ij
        f = np.zeros((n, 3))
        np.add.at(f, i, pair)
        np.add.at(f, j, -pair)
        f -= p.drag_kg_s * v
        low = x[:, 2] < r
        f[low, 2] += p.wall_stiffness_n_m * (r[low] - x[low, 2])
        high = box[2] - x[:, 2] < r
        f[high, 2] -= p.wall_stiffness_n_m * (r[high] - (box[2] - x[high, 2]))
        v += 5.0 * f / m[:, None]
        speed = np.linalg.norm(v, axis=1)
        v *= np.minimum(1.0, limit / np.maximum(speed, 1e-300))[:, None]
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def peak_bytes_per_particle(n: int) -> float:
    tracemalloc.start()
    scenario, state = dense_packing(n, seed=1)
    mechanics = Mechanics(scenario)
    mechanics.rebuild(state)
    mechanics.compute_forces(state, update_history=True)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / n


def main(sizes: list[int]) -> None:
    """Per N: all numba threads (wall rate, and per CPU-second of this process as the OS counts
    it, which stays meaningful on a shared machine), then one thread, then NumPy."""
    threads = numba.get_num_threads()
    print(f"numba threads: {threads}, threading layer: ", end="")
    warm_scenario, warm_state = dense_packing(2000)
    porofilm_step_seconds(warm_scenario, warm_state, 3)
    print(numba.threading_layer())
    print(f"{'N':>9} {'M p-s/s wall':>13} {'per CPU-s':>10} {'1 thread':>9} {'rebuild/step':>12} "
          f"{'numpy M p-s/s':>14} {'ratio':>7} {'CPU ns/particle':>16} {'vs smallest':>11} {'peak B/particle':>16}")
    base_cost = None
    for n in sizes:
        # the same 20-step trials at every N, so that every packing relaxes alike and the
        # list is rebuilt at the same rate
        trials = 5 if n <= 100_000 else 3
        seconds, cpu_seconds, rebuild_rate = porofilm_step_seconds(*dense_packing(n), 20, trials)
        numba.set_num_threads(1)
        single_seconds, _, _ = porofilm_step_seconds(*dense_packing(n), 20, trials)
        numba.set_num_threads(threads)
        numpy_steps = 3 if n <= 100_000 else 1
        numpy_seconds = numpy_step_seconds(*dense_packing(n), numpy_steps)
        cost = cpu_seconds / n * 1e9
        base_cost = base_cost or cost
        print(
            f"{n:>9} {n / seconds / 1e6:>13.2f} {n / cpu_seconds / 1e6:>10.2f} {n / single_seconds / 1e6:>9.2f} "
            f"{rebuild_rate:>12.3f} {n / numpy_seconds / 1e6:>14.3f} {numpy_seconds / seconds:>7.1f} {cost:>16.1f} "
            f"{cost / base_cost:>11.2f} {peak_bytes_per_particle(n):>16.0f}",
            flush=True,
        )


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [10_000, 100_000, 1_000_000])
