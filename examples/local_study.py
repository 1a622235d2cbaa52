"""A local Bayesian study of the membrane family on the quick scenario, two worker processes,
SQLite storage, then its report.

    python examples/local_study.py [OUT_DIR]
"""

import sys
from pathlib import Path

from porofilm.analysis.report import build_report
from porofilm.analysis.trace import load_study
from porofilm.objective import family_objective
from porofilm.optimize import family_space, optimize
from porofilm.optimize.executors import ProcessExecutor

out = Path(sys.argv[1] if len(sys.argv) > 1 else "studies/example")
out.mkdir(parents=True, exist_ok=True)
storage = f"sqlite:///{out / 'membrane.db'}"
objective = family_objective("membrane", steps=None, out_root=out / "runs", scenario="quick")
executor = ProcessExecutor(2)
try:
    result = optimize(objective, family_space("membrane"), budget=20, acquisition="logei", seed=0,
                      storage=storage, workers=2, study_name="membrane-logei", executor=executor,
                      study_attrs={"family": "membrane", "objective_kind": "family"})
finally:
    executor.close()
print("best design", result.best_params, "posterior mean N_bio", round(result.best_value, 1))
build_report([load_study(storage, "membrane-logei")], out / "report")
print(f"report: {out / 'report' / 'index.html'}")
