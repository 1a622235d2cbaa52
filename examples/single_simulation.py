"""One simulation: the paper's membrane at its optimum, 3000 steps, with a render at the end.

    python examples/single_simulation.py [OUT_DIR]
"""

import sys
from dataclasses import replace
from pathlib import Path

from porofilm.observe.render import render_slice
from porofilm.run_directory import prepare, with_overrides
from porofilm.scenario import load_scenario

out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/example-membrane")
scenario = with_overrides(load_scenario("membrane"), steps=3000, seed=7)
scenario = replace(scenario, output=replace(scenario.output, checkpoint_every=1000))
simulation = prepare(scenario, out)
summary = simulation.run(progress=lambda step, particles, _: print(f"step {step}: {particles} particles"))
print(summary)
state = simulation.state
render_slice(out / "slice.png", scaffold=simulation.scaffold, positions_m=state.live("positions"),
             radii_m=state.live("radius"), species=state.live("species"), box_m=scenario.box.lengths)
print(f"outputs in {out}: timeseries.csv, zprofile.csv, snapshots/*.vtp, slice.png")
