"""Each subpackage's public surface resolves, and the analysis surface stays lazy (no numba at CLI import)."""

import subprocess
import sys

import compliant_grasp.analysis as analysis
import compliant_grasp.models as models
import compliant_grasp.sim as sim
import compliant_grasp.videos as videos


def test_every_exported_name_resolves():
    for pkg in (models, sim, videos, analysis):
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, (pkg.__name__, name)


def test_cli_import_does_not_compile_the_solver():
    code = "import sys, compliant_grasp.analysis.cli; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
