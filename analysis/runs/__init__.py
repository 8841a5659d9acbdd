"""Sweeps: a design grid run on a backend, skipping what the store holds, and where the trials run.

Public surface: :func:`run_sweep` with a :class:`Runner` from
:func:`analytic_runner` or :func:`engine_runner`, its :class:`SweepSummary`,
and :func:`make_executor` (``local`` or ``ray``) to run a runner's trials
elsewhere.
"""

from .executors import EXECUTORS, ExecutorStats, LocalExecutor, RayExecutor, make_executor
from .pool import Unfinished, guarded_map
from .progress import Progress
from .runners import (
    BACKEND_MODULES, ENGINE_IMPLS, IN_FLIGHT, STOP, Runner, analytic_runner, backend_module, engine_runner, lookahead,
)
from .sweep import SweepSummary, cells, run_sweep, succeeds

__all__ = [
    "BACKEND_MODULES", "backend_module", "ENGINE_IMPLS", "EXECUTORS", "ExecutorStats", "IN_FLIGHT", "LocalExecutor",
    "Progress", "RayExecutor", "Runner", "STOP", "SweepSummary",
    "Unfinished", "analytic_runner", "cells", "engine_runner", "guarded_map", "lookahead", "make_executor",
    "run_sweep", "succeeds",
]
