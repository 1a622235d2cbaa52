"""Mechanics throughput: the force + integrate step on dense random packings.

For N = 1e4, 1e5 and 1e6 particles (diameters 0.8-1.36 um, packing fraction ~0.5, x/y periodic
with walls in z) this times one full porofilm step (half kick, drift, the neighbour-list rebuild
amortized at the rate the run loop needs it, all forces, half kick) and the same step written
with NumPy and scipy's cKDTree, in the same process. It prints particle-steps per wall second,
per CPU second (the process's CPU time, which includes threads spinning while they wait) and
with one thread, the ratio to the NumPy version, the CPU cost per particle relative to the
smallest N (linearity) and the peak memory per particle. Each porofilm figure is the median
of consecutive 20-step trials (5, or 3 at 10^6; the machine is shared and noisy).

It times the integrator's passes alone (``integrate.kick_drift.one_thread``, measuring the
displacement and not, and ``half_kick.one_thread``) against the same arithmetic in NumPy, CPU ns
per particle, medians of alternating rounds.

It then times the force pass alone with its fixed block partition (``forces.block_layout``,
the same forces on any thread count) against the previous partition into one block per
thread (forces that depend on the thread count), alternating the two in the same process, on
one thread and on all: medians of ns per particle and their ratio.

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
from porofilm.sim.kernels import forces as force_kernels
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
            mechanics.half_kick(state, 5.0, integration.speed_limit_m_s)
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


@numba.njit(cache=True, parallel=True, error_model="numpy", fastmath={"contract"})
def thread_block_forces(
    positions, velocities, radius, outer_radius, mass, binding, offsets, indices, count, box, periodic,
    list_cutoff, contact_stiffness, contact_damping, adhesion_stiffness,
    wall_stiffness, wall_damping, wall_tangential_stiffness, wall_friction, dt, update_history, history_reach,
    anchor_stiffness, drag, wall_shear, forces, buffers,
):
    """The previous partition, for comparison: thread t of T = len(buffers) + 1 takes the t-th
    contiguous block of rows into ``forces`` (t = 0) or ``buffers[t - 1]``, summed in thread
    order afterwards; the sum depends on T."""
    threads = buffers.shape[0] + 1
    block = (count + threads - 1) // threads
    # each thread's rows are one block of the force pass's own block function: it clears its
    # buffer's rows from its first to the last, and row i of buffers[t - 1] is spill row
    # (t - 1) capacity + i
    capacity = buffers.shape[1]
    spill = buffers.reshape(-1, 3)
    block_high = np.full(threads, count, dtype=np.int64)
    block_base = np.array([max(0, (t - 1) * capacity + t * block) for t in range(threads)], dtype=np.int64)
    for t in numba.prange(threads):
        force_kernels._block_forces(
            t, positions, velocities, radius, outer_radius, mass, binding, offsets, indices, count, box, periodic,
            list_cutoff, contact_stiffness, contact_damping, adhesion_stiffness, wall_stiffness, wall_damping,
            wall_tangential_stiffness, wall_friction, dt, update_history, history_reach, anchor_stiffness, drag,
            False, wall_shear, forces, spill, block, block_high, block_base,
        )
    if threads > 1:
        for i in numba.prange(block, count):
            fx = forces[i, 0]
            fy = forces[i, 1]
            fz = forces[i, 2]
            for t in range(1, i // block + 1):
                fx += buffers[t - 1, i, 0]
                fy += buffers[t - 1, i, 1]
                fz += buffers[t - 1, i, 2]
            forces[i, 0] = fx
            forces[i, 1] = fy
            forces[i, 2] = fz


def partition_costs(n: int, threads: int, rounds: int = 7, passes: int = 10) -> tuple[float, float]:
    """(CPU ns per particle of the fixed block partition, of one block per thread): medians over
    ``rounds`` alternating rounds of ``passes`` force passes each, on ``threads`` threads. CPU
    time of this process (all its threads), which other jobs on a shared machine disturb less
    than wall time."""
    scenario, state = dense_packing(n, seed=2)
    mechanics = Mechanics(scenario)
    mechanics.rebuild(state)
    mechanics.compute_forces(state, update_history=True)
    p = scenario.mechanics
    buffers = np.zeros((threads - 1, state.capacity, 3))
    old_forces = np.zeros_like(state.forces)

    def old() -> None:
        thread_block_forces(
            state.positions, state.velocities, state.radius, state.outer_radius, state.mass, mechanics.binding,
            mechanics.offsets, mechanics.indices, n, mechanics.box, mechanics.periodic,
            mechanics.list_cutoff, p.contact_stiffness_n_m, p.contact_damping_per_s, p.adhesion_stiffness_per_s2,
            p.wall_stiffness_n_m, p.wall_damping_per_s, p.wall_tangential_stiffness_n_m, p.wall_friction,
            scenario.integration.dt_s, False, np.inf, p.anchor_stiffness, p.drag_kg_s, state.wall_shear,
            old_forces, buffers,
        )

    def new() -> None:
        mechanics.compute_forces(state, update_history=False)

    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        old()
        new()
        times = {old: [], new: []}
        for _ in range(rounds):
            for kind in (new, old):
                start = time.process_time()
                for _ in range(passes):
                    kind()
                times[kind].append((time.process_time() - start) / passes / n * 1e9)
    finally:
        numba.set_num_threads(before)
    scale = np.abs(old_forces[:n]).max()
    assert np.allclose(state.forces[:n], old_forces[:n], rtol=1e-9, atol=1e-9 * scale)
    return statistics.median(times[new]), statistics.median(times[old])


def integrator_costs(n: int, rounds: int = 7, passes: int = 50) -> dict[str, tuple[float, float]]:
    """CPU ns per particle of each integrator pass on one thread, and of the same arithmetic in
    NumPy (kick, cap, drift, wrap, bad count, stale count), medians of alternating rounds:
    {pass: (porofilm, numpy)}. Every particle's kick exceeds the cap, as in a colony."""
    rng = np.random.default_rng(1)
    box = np.array([25e-6, 25e-6, 50e-6])
    periodic = np.array([True, True])
    positions = rng.uniform(0.1, 0.9, (n, 3)) * box
    velocities = rng.normal(0.0, 1e-9, (n, 3))
    forces = rng.normal(0.0, 1e-12, (n, 3))
    mass = rng.uniform(2e-17, 9e-17, n)
    reference = positions + rng.normal(0.0, 1e-7, (n, 3))
    half_dt, dt, limit, half_skin = 5.0, 10.0, 1e-9, 0.25e-6

    def numpy_kick(v):
        v = v + half_dt * forces / mass[:, None]
        speed = np.sqrt(np.einsum("ij,ij->i", v, v))
        return v * np.where(speed > limit, limit / speed, 1.0)[:, None]

    def numpy_kick_drift(measure):
        v = numpy_kick(velocities)
        x = positions + dt * v
        x[:, :2] %= box[:2]
        bad = np.count_nonzero(~((x >= 0.0) & (x <= box)).all(axis=1))
        if measure:
            d = x - reference
            d[:, :2] -= box[:2] * np.round(d[:, :2] / box[:2])
            bad += np.count_nonzero(np.einsum("ij,ij->i", d, d) > half_skin**2)
        return bad

    cases = {
        "kick and drift": (
            lambda: integrate.kick_drift.one_thread(positions, velocities, forces, mass, reference, n, half_dt, dt,
                                                    limit, box, periodic, False, half_skin),
            lambda: numpy_kick_drift(False)),
        "kick and drift, measuring": (
            lambda: integrate.kick_drift.one_thread(positions, velocities, forces, mass, reference, n, half_dt, dt,
                                                    limit, box, periodic, True, half_skin),
            lambda: numpy_kick_drift(True)),
        "closing kick": (
            lambda: integrate.half_kick.one_thread(velocities, forces, mass, n, half_dt, limit),
            lambda: numpy_kick(velocities)),
    }
    costs = {}
    for name, (ours, theirs) in cases.items():
        ours()
        samples = ([], [])
        for _ in range(rounds):
            for k, run in enumerate((ours, theirs)):
                start = time.process_time()
                for _ in range(passes):
                    run()
                samples[k].append((time.process_time() - start) / passes / n * 1e9)
        costs[name] = (statistics.median(samples[0]), statistics.median(samples[1]))
    return costs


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
    print("\nintegrator passes on one thread, CPU ns per particle (medians): porofilm vs NumPy")
    print(f"{'N':>9} {'pass':>26} {'porofilm':>9} {'numpy':>8} {'ratio':>6}")
    numba.set_num_threads(1)
    for n in sizes:
        for name, (ours, theirs) in integrator_costs(n, rounds=7 if n <= 100_000 else 3).items():
            print(f"{n:>9} {name:>26} {ours:>9.2f} {theirs:>8.2f} {theirs / ours:>6.1f}", flush=True)
    numba.set_num_threads(threads)
    print("\nforce pass, CPU ns per particle (medians): fixed blocks (any thread count, same forces) vs one block per thread")
    print(f"{'N':>9} {'threads':>7} {'blocks':>6} {'fixed':>8} {'per-thread':>10} {'ratio':>6}")
    for n in sizes:
        for count in sorted({1, threads}):
            fixed, per_thread = partition_costs(n, count, rounds=7 if n <= 100_000 else 3)
            blocks = force_kernels.block_layout(n)[0]
            print(f"{n:>9} {count:>7} {blocks:>6} {fixed:>8.1f} {per_thread:>10.1f} {fixed / per_thread:>6.3f}", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [10_000, 100_000, 1_000_000])
