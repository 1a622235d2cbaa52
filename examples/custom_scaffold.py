"""A scaffold porofilm does not ship: a voxel image (here a random gyroid-like sponge made with
NumPy; a micro-CT TIFF stack works the same through VoxelScaffold.from_tiff), its metrics, its STL
for printing, and a short simulation through it.

    python examples/custom_scaffold.py [OUT_DIR]
"""

import sys
from pathlib import Path

import numpy as np

from porofilm.geometry.custom import VoxelScaffold
from porofilm.geometry.export import export_stl
from porofilm.run_directory import with_overrides
from porofilm.scenario import load_scenario
from porofilm.sim.simulation import Simulation

out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/example-custom")
out.mkdir(parents=True, exist_ok=True)
scenario = with_overrides(load_scenario("quick"), steps=1500)
voxel = 0.4e-6
shape = tuple(int(round(length / voxel)) for length in scenario.box.lengths)
x, y, z = np.meshgrid(*[np.arange(n) * voxel * 2 * np.pi / 5e-6 for n in shape], indexing="ij")
gyroid = np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)
low, high = scenario.regions.material_z_m
in_material = (z * 5e-6 / (2 * np.pi) >= low) & (z * 5e-6 / (2 * np.pi) <= high)
solid = (gyroid > 0.9) & in_material
np.save(out / "sponge.npy", solid)
scaffold = VoxelScaffold.from_array(solid, voxel)
print("metrics:", scaffold.metrics())
export_stl(scaffold, out / "sponge.stl", spacing_m=voxel)
summary = Simulation(scenario, out_dir=out / "run", scaffold=scaffold).run()
print(summary)
print("the same from the command line:")
print(f"  porofilm simulate --scenario quick --scaffold {out / 'sponge.npy'} --out {out / 'run-cli'}")
