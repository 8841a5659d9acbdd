"""Choosing the headless GL backend: valid names, a clear message naming what to install."""

import subprocess
import sys

import pytest

from compliant_grasp.models import ParameterError
from compliant_grasp.videos.gl import INSTALL_HINT, RenderError, check_backend, use_backend


def test_unknown_backend_lists_the_choices():
    with pytest.raises(ParameterError, match="gl='vulkan' is not valid; choose one of: egl, osmesa"):
        check_backend("vulkan")
    assert check_backend(" EGL ") == "egl"


def test_switching_platform_in_one_process_is_refused_clearly():
    use_backend("egl")
    with pytest.raises(RenderError, match="new process with MUJOCO_GL=osmesa"):
        use_backend("osmesa")
    use_backend("egl")  # the bound backend stays usable


def test_osmesa_renders_or_says_what_to_install():
    """In a fresh process: OSMesa renders a frame where libOSMesa exists, else the message names the package."""
    code = (
        "from compliant_grasp.videos.gl import use_backend\n"
        "use_backend('osmesa')\n"
        "import mujoco\n"
        "s = mujoco.MjSpec(); s.worldbody.add_geom(size=[0.1, 0, 0]); m = s.compile()\n"
        "with mujoco.Renderer(m, 16, 16) as r:\n"
        "    r.update_scene(mujoco.MjData(m)); print(r.render().shape)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={"PATH": "/usr/bin:/bin", "HOME": "/tmp"})
    if proc.returncode == 0:
        assert "(16, 16, 3)" in proc.stdout
    else:
        assert "RenderError" in proc.stderr and INSTALL_HINT["osmesa"] in proc.stderr, proc.stderr[-2000:]
        assert "--gl egl" in proc.stderr
