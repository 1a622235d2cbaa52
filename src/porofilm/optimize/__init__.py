"""Bayesian design optimization: design spaces, a BoTorch sampler, Optuna studies, executors.

    from porofilm.optimize import DesignSpace, IntParam, FloatParam, optimize

Names are imported on first use, so that worker processes which only unpickle an objective
do not load torch.
"""

from __future__ import annotations

from porofilm.lazy_exports import lazy_exports

_EXPORTS = {
    "DesignSpace": "porofilm.optimize.space",
    "IntParam": "porofilm.optimize.space",
    "FloatParam": "porofilm.optimize.space",
    "family_space": "porofilm.optimize.space",
    "optimize": "porofilm.optimize.study",
    "OptimizationResult": "porofilm.optimize.study",
    "StudyProgress": "porofilm.optimize.study",
    "evaluation_seed": "porofilm.optimize.study",
    "open_storage": "porofilm.optimize.study",
    "BayesianSampler": "porofilm.optimize.sampler",
    "SamplerSettings": "porofilm.optimize.sampler",
    "SeedRecipeSampler": "porofilm.optimize.sampler",
    "make_sampler": "porofilm.optimize.sampler",
    "ACQUISITIONS": "porofilm.optimize.sampler",
    "InlineExecutor": "porofilm.optimize.executors",
    "ProcessExecutor": "porofilm.optimize.executors",
    "DaskExecutor": "porofilm.optimize.executors",
    "BenchmarkObjective": "porofilm.optimize.benchmark_problems",
    "objective_space": "porofilm.optimize.benchmark_problems",
    "BENCHMARK_OBJECTIVES": "porofilm.optimize.benchmark_problems",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
