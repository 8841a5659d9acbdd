"""The analytic backend: the quasi-static push solved from the equations (the peer of :mod:`compliant_grasp.sim`).

Public surface, with the same signatures as the engine's
(:class:`compliant_grasp.models.Backend`): :func:`run_trial`,
:func:`run_trials` and :func:`xc_max`; also :func:`scan_trials` (every xc of
one scan), :func:`push_right` (one right-finger push), :func:`scan_grid` and
:func:`run_grid` (a whole grid on worker processes), :class:`SolverOptions`
and :func:`code_version` (the source the results depend on).

The compiled kernel (:mod:`.kernel`, a package of concepts) compiles on first
use and is cached on disk in a folder named by :func:`code_version`;
:mod:`.statics` and :mod:`.reference` are the plain, slow equations that
cross-check it.
"""

from .grid_scan import CellScan, GridSummary, StepCertificate, certify_step, run_grid, scan_grid
from .trials import (
    BACKEND, DEFAULT_OPTIONS, MESSAGES, SOLVER_OPTIONS, SolverOptions, push_right, run_trial, run_trials, scan_trials,
    xc_max,
)
from .version import code_version

__all__ = [
    "BACKEND", "CellScan", "DEFAULT_OPTIONS", "GridSummary", "MESSAGES", "SOLVER_OPTIONS", "SolverOptions",
    "StepCertificate", "certify_step", "code_version", "push_right", "run_grid", "run_trial", "run_trials",
    "scan_grid", "scan_trials", "xc_max",
]
