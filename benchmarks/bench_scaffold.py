"""Cost of the scaffold contact force against the cell-cell force, per particle-step.

A dense random packing of 100,000 particles in the paper's 50 um box (x, y periodic), with every
particle whose centre would lie inside the scaffold's solid moved out of the list (in a run,
centres stay in the pores), for each family at the paper's optimum. The script times all the
forces without the scaffold (contact, adhesion, walls, anchoring, drag over the half neighbour
list) and the scaffold kernel (SDF, gradient and contact for every particle) under each contact law
(``nufeb``: sphere by sphere over the lattice points listed at a neighbour-list build, whose
cost is printed apart; ``nufeb-layers``: the spheres' layer mean; ``wall``: the stiff wall law)
in the same process and prints medians and their ratio.

    python benchmarks/bench_scaffold.py [N]
"""

from __future__ import annotations

import statistics
import sys
import time

import dataclasses
import itertools

import numba
import numpy as np

from porofilm.geometry import make_scaffold
from porofilm.scenario import BoxSpec, GridSpec, InoculumSpec, Scenario
from porofilm.sim.mechanics import Mechanics
from porofilm.sim.scaffold_contact import ScaffoldContact
from porofilm.sim.state import ParticleState

DESIGNS = (("membrane", 10, 0.1), ("lattice", 1, 0.5), ("spheres", 7, 1.1))


def packing(n: int, seed: int = 0) -> tuple[Scenario, ParticleState]:
    rng = np.random.default_rng(seed)
    scenario = Scenario(name="bench", steps=1, box=BoxSpec(), nutrients=None, grid=GridSpec((1, 1, 1)),
                        inoculum=InoculumSpec(count=1))
    diameters = rng.uniform(0.8e-6, 1.36e-6, n)
    state = ParticleState.empty(n)
    positions = rng.uniform(0, 1, (n, 3)) * 50e-6
    positions[:, 2] = np.clip(positions[:, 2], diameters, 50e-6 - diameters)
    state.add(positions, radius=diameters / 2, mass=150 * np.pi / 6 * diameters**3)
    return scenario, state


def median_seconds(call, repeats: int = 15) -> float:
    call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(n: int) -> None:
    scenario, state = packing(n)
    mechanics = Mechanics(scenario)
    mechanics.rebuild(state)
    pair = median_seconds(lambda: mechanics.compute_forces(state, update_history=True))
    print(f"{n} particles; all forces without scaffold: {pair * 1e3:.2f} ms ({pair / n * 1e9:.1f} ns/particle)")
    print(f"{'scaffold':<10} {'N':>3} {'D':>5} {'law':>6} {'scaffold ms':>12} {'ns/particle':>12} "
          f"{'vs cell-cell':>13} {'touching':>9} {'list build ms':>14}")
    for (family, n_unit, d_bar), law in itertools.product(DESIGNS, ("nufeb", "nufeb-layers", "wall")):
        scaffold = make_scaffold(family, n_unit, d_bar)
        in_fluid = ParticleState.empty(n)
        keep = scaffold.sdf(state.live("positions")) > 0
        in_fluid.add(state.live("positions")[keep], radius=state.live("radius")[keep], mass=state.live("mass")[keep])
        law_scenario = dataclasses.replace(scenario, scaffold=dataclasses.replace(scenario.scaffold, contact=law))
        contact = ScaffoldContact(scaffold, law_scenario)
        binding = np.zeros(in_fluid.capacity)
        reference = in_fluid.live("positions").copy()
        build = median_seconds(lambda: contact.rebuild(in_fluid, reference, numba.get_num_threads()), repeats=5)
        seconds = median_seconds(lambda: contact(in_fluid, binding))
        m = in_fluid.count
        touching = int(np.count_nonzero(scaffold.sdf(in_fluid.live("positions")) < in_fluid.radius[:m]))
        seconds *= n / m  # per particle of the full packing, as the cell-cell time is
        print(f"{family:<10} {n_unit:>3} {d_bar:>5} {law:>6} {seconds * 1e3:>12.2f} {seconds / n * 1e9:>12.1f} "
              f"{100 * seconds / pair:>12.1f}% {touching:>9} {build * 1e3:>14.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
