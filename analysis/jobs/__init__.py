"""The main job, ``compliant-grasp validate``: both backends swept over the paper's grid, then the report and videos.

Public surface: :func:`validate`, and its pieces :func:`run_sweeps`,
:func:`write_report`, :func:`report_videos` and :func:`convergence`.
"""

from .validate import (
    BACKENDS, convergence, named_cells, render_videos, report_videos, run_sweeps, validate, write_report,
)

__all__ = ["BACKENDS", "convergence", "named_cells", "render_videos", "report_videos", "run_sweeps", "validate",
           "write_report"]
