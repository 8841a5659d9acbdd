"""The MuJoCo engine driver: push, contact classification, outcomes, batch runs.

Public surface: :func:`run_trial` and :func:`xc_max` (the CLI's ``--backend
engine``), :func:`run_trials` (many trials on one batch, yielding finished
results as they end, for the sweep), and ``DEFAULT_OPTIONS``.
"""

from compliant_grasp.models import EngineOptions

from .api import run_trial, xc_max
from .driver import BACKEND, run_trials

DEFAULT_OPTIONS = EngineOptions()

__all__ = ["BACKEND", "DEFAULT_OPTIONS", "run_trial", "run_trials", "xc_max"]
