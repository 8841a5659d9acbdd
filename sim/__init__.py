"""The MuJoCo engine backend: the quasi-static push simulated on ``mujoco.batch``.

Public surface, with the same signatures as the analytic solver's
(:class:`compliant_grasp.models.Backend`): :func:`run_trial`, :func:`run_trials`
(many trials on one batch, yielding finished results as they end) and
:func:`xc_max`; the grasp test after a push (problem.md section 8): :func:`grasp_trials` and
:func:`grasp_trial`, and under the push-on rule :func:`push_on_grasp_trials`; also ``DEFAULT_OPTIONS`` and :func:`code_version`.
"""

from compliant_grasp.models import EngineOptions

from .api import run_trial, run_trials, xc_max
from .driver import BACKEND
from .grasp import grasp_code_version, grasp_trial, grasp_trials
from .grasp_pushon import push_on_code_version, push_on_grasp_trials
from .model import RESULT_SOURCES, code_version

DEFAULT_OPTIONS = EngineOptions()

__all__ = ["BACKEND", "DEFAULT_OPTIONS", "RESULT_SOURCES", "code_version", "grasp_code_version", "grasp_trial",
           "grasp_trials", "push_on_code_version", "push_on_grasp_trials", "run_trial", "run_trials", "xc_max"]
