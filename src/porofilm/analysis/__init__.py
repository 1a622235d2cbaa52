"""Study analysis: the paper's figures, tables and statistics from a study or a trace.

Data functions (``figure_data``, ``statistics``) return numbers; drawing functions
(``drawing``) draw them; ``build_report`` writes figures (PNG, PDF), stats.json and a
self-contained index.html. ``characterize`` runs sweeps along one design variable.
"""

from porofilm.analysis.characterize import characterization_designs, characterize
from porofilm.analysis.design_space import (
    DEFAULT_TARGETS,
    DesignBounds,
    TargetRegion,
    default_target,
    family_bounds,
    parse_target,
)
from porofilm.analysis.report import build_report
from porofilm.analysis.runs import RunOutput, read_run
from porofilm.analysis.statistics import (
    TargetEfficiency,
    compare_studies,
    sample_statistics,
    sampling_batches,
    target_efficiency,
)
from porofilm.analysis.surface import DesignSurface, FittedSurface, fit_surface
from porofilm.analysis.trace import StudyTrace, load_study, load_trace_csv

__all__ = [
    "DEFAULT_TARGETS",
    "DesignBounds",
    "DesignSurface",
    "FittedSurface",
    "RunOutput",
    "StudyTrace",
    "TargetEfficiency",
    "TargetRegion",
    "build_report",
    "characterization_designs",
    "characterize",
    "compare_studies",
    "default_target",
    "family_bounds",
    "fit_surface",
    "load_study",
    "load_trace_csv",
    "parse_target",
    "read_run",
    "sample_statistics",
    "sampling_batches",
    "target_efficiency",
]
