"""Studies beyond the paper, each from the result store: friction and width, the continuous optimum, engine
settings, and the engine's push-speed and time-step certificate.

Public surface: :func:`friction_study`, :func:`width_study`, :func:`optimum_study`,
:func:`sensitivity` (with :data:`SUBSETS`), :func:`certify_settings`, :func:`bench_scan` (the engine's
two scans compared), and
:func:`write_json` / :func:`write_studies` to save them for the report.
"""

from .friction_width import FrictionStudy, WidthStudy, friction_study, width_study, write_json
from .optimum import DEFAULT_READINGS, OptimumSettings, OptimumStudy, optimum_study, write_studies
from .engine_settings import SUBSETS
from .sensitivity import SensitivityStudy, sensitivity
from .speed_certificate import certify_settings
from .scan_bench import bench_scan

__all__ = [
    "DEFAULT_READINGS", "FrictionStudy", "OptimumSettings", "OptimumStudy", "SUBSETS", "SensitivityStudy",
    "WidthStudy", "bench_scan", "certify_settings", "friction_study", "optimum_study", "sensitivity", "width_study", "write_json",
    "write_studies",
]
