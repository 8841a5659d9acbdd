"""Each subpackage's public surface resolves, and starting the CLI loads no plotting or video library."""

import importlib
import subprocess
import sys

import pytest

PACKAGES = ("models", "sim", "videos", "analysis.solver", "analysis.store", "analysis.runs", "analysis.evaluation",
            "analysis.studies", "analysis.report", "analysis.jobs", "analysis.cli")


@pytest.mark.parametrize("name", PACKAGES)
def test_every_exported_name_resolves(name):
    pkg = importlib.import_module(f"compliant_grasp.{name}")
    assert pkg.__all__, name
    for attr in pkg.__all__:
        assert getattr(pkg, attr) is not None, (pkg.__name__, attr)


def test_cli_start_loads_no_plotting_or_video_library():
    code = "import sys, compliant_grasp.analysis.cli; print(sorted(m for m in ('matplotlib', 'imageio') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
