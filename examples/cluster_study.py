"""A sphere-packing study evaluated on a Dask cluster.

Start a scheduler and workers first, e.g. on a SLURM machine through dask-jobqueue (below), or
by hand: `dask scheduler` on one node and `dask worker tcp://HOST:8786 --nthreads 1` on others.
The optimizer process is the only writer to the study; a journal file suits shared filesystems.

    python examples/cluster_study.py tcp://HOST:8786          # an existing scheduler
    python examples/cluster_study.py slurm                    # start 8 SLURM jobs
"""

import sys
from pathlib import Path

from porofilm.objective import family_objective
from porofilm.optimize import family_space, optimize
from porofilm.optimize.executors import DaskExecutor

target = sys.argv[1] if len(sys.argv) > 1 else "slurm"
if target == "slurm":
    from dask_jobqueue import SLURMCluster
    from distributed import Client

    cluster = SLURMCluster(cores=1, processes=1, memory="4GB", walltime="02:00:00")
    cluster.scale(jobs=8)
    executor = DaskExecutor(Client(cluster), capacity=8, owns_client=True)
else:
    executor = DaskExecutor.connect(target)
out = Path("studies/spheres-cluster")
out.mkdir(parents=True, exist_ok=True)
objective = family_objective("spheres", steps=15000, out_root=out / "runs")
try:
    result = optimize(objective, family_space("spheres"), budget=500, acquisition="ei", seed=0,
                      storage=f"journal:{out / 'spheres.log'}", workers=executor.capacity,
                      study_name="spheres-ei", executor=executor,
                      study_attrs={"family": "spheres", "objective_kind": "family"})
finally:
    executor.close()
print(result.best_params, result.best_value)
