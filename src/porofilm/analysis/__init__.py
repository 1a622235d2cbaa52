"""Study analysis: the paper's figures, tables and statistics from a study or a trace.

Data functions (``figure_data``, ``statistics``) return numbers; drawing functions
(``drawing``) draw them; ``build_report`` writes figures (PNG, PDF), stats.json and a
self-contained index.html, opening with what was run and what it found (``findings``),
named from each study and its run directories (``describe``). ``characterize`` runs sweeps
along one design variable.

Names are imported on first use, so that ``porofilm --help`` does not load matplotlib.
"""

from porofilm.lazy_exports import lazy_exports

_HOMES = {
    "characterization_designs": "characterize",
    "characterize": "characterize",
    "StudyLabels": "describe",
    "scenario_facts": "describe",
    "study_labels": "describe",
    "study_scenario": "describe",
    "PAPER_BOX_M": "design_space",
    "TargetChoice": "design_space",
    "target_on_box": "design_space",
    "DesignBounds": "design_space",
    "TargetRegion": "design_space",
    "default_target": "design_space",
    "family_bounds": "design_space",
    "parse_target": "design_space",
    "findings_block": "findings",
    "findings_sentences": "findings",
    "format_number": "findings",
    "run_block": "findings",
    "run_sentences": "findings",
    "build_report": "report",
    "RunOutput": "run_results",
    "read_run": "run_results",
    "read_scenario": "run_results",
    "TargetEfficiency": "statistics",
    "compare_studies": "statistics",
    "difference_interval": "statistics",
    "sample_statistics": "statistics",
    "sampling_batches": "statistics",
    "target_efficiency": "statistics",
    "DesignSurface": "surface",
    "FittedSurface": "surface",
    "fit_surface": "surface",
    "StudyTrace": "trace",
    "load_study": "trace",
    "load_trace_csv": "trace",
}

__all__ = sorted(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, {name: f"{__name__}.{home}" for name, home in _HOMES.items()})
