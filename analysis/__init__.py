"""The analytic quasi-static solver, sweeps, store, comparison, figures, reports and the CLI.

Public surface, loaded on first use so that importing the CLI does not compile
the solver's numba kernel:

- solver: ``run_trial``, ``run_trials``, ``xc_max``, ``SolverOptions``
- whole grid: ``scan_grid`` (parallel analytic scan of a SweepGrid)
- store and sweeps: ``ResultStore``, ``run_sweep``, ``analytic_runner``, ``engine_runner``
- results: ``workspace``, ``build_report``, ``validate``
"""

import importlib

_EXPORTS = {
    "run_trial": "solver", "run_trials": "solver", "xc_max": "solver", "SolverOptions": "solver",
    "scan_grid": "analytic_sweep",
    "ResultStore": "store",
    "run_sweep": "sweep", "analytic_runner": "sweep", "engine_runner": "sweep",
    "workspace": "workspace",
    "build_report": "report",
    "validate": "validate",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
