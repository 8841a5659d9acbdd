"""Choosing MuJoCo's headless OpenGL backend (EGL or OSMesa) for offscreen rendering.

MuJoCo binds its GL context class when ``mujoco.rendering.classic.gl_context``
is first imported (by ``import mujoco``), from ``MUJOCO_GL``; PyOpenGL binds its
platform once, when ``OpenGL`` is first imported, from ``PYOPENGL_PLATFORM``.
:func:`use_backend` sets both, and rebinds MuJoCo's choice when ``mujoco`` was
imported earlier without OpenGL being loaded yet (the usual case: the default
GLFW binding does not load PyOpenGL). A process whose PyOpenGL is already bound
to another platform cannot switch; it gets a clear error instead.
"""

from __future__ import annotations

import importlib
import os
import sys

from compliant_grasp.models import CompliantGraspError, ParameterError

BACKENDS = ("egl", "osmesa")

INSTALL_HINT = {
    "egl": "EGL needs libEGL with a Mesa or GPU driver (Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri)",
    "osmesa": "OSMesa needs the software renderer library (Debian/Ubuntu: apt-get install libosmesa6)",
}


class RenderError(CompliantGraspError):
    """Offscreen rendering could not start (no working GL backend) or failed."""


def default_backend() -> str:
    """``MUJOCO_GL`` when it names a headless backend, else ``egl``."""
    env = os.environ.get("MUJOCO_GL", "").strip().lower()
    return env if env in BACKENDS else "egl"


def check_backend(name: str) -> str:
    """Validate a backend name; ParameterError lists the valid choices."""
    key = str(name).strip().lower()
    if key not in BACKENDS:
        raise ParameterError(f"gl={name!r} is not valid; choose one of: {', '.join(BACKENDS)}")
    return key


def failure_message(name: str, error: BaseException) -> str:
    """What failed, what to install, and the other backend to try."""
    other = [b for b in BACKENDS if b != name][0]
    return (f"offscreen OpenGL with MUJOCO_GL={name} failed ({type(error).__name__}: {error}). "
            f"{INSTALL_HINT[name]}; or try --gl {other} ({INSTALL_HINT[other]}).")


def use_backend(name: str) -> None:
    """Make ``mujoco.Renderer`` use the headless backend ``name`` ('egl' or 'osmesa').

    Raises ParameterError for an unknown name, RenderError when the backend
    cannot be loaded or the process is already bound to another GL platform.
    """
    name = check_backend(name)
    bound = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    if "OpenGL" in sys.modules and bound and bound != name:
        raise RenderError(
            f"this process already loaded PyOpenGL for PYOPENGL_PLATFORM={bound}, so it cannot render "
            f"with {name}; run it in a new process with MUJOCO_GL={name} set before Python starts")
    os.environ["MUJOCO_GL"] = name
    os.environ["PYOPENGL_PLATFORM"] = name
    try:
        module = sys.modules.get("mujoco.rendering.classic.gl_context")
        if module is None:
            import mujoco  # noqa: F401  (binds gl_context from the environment just set)
            module = sys.modules["mujoco.rendering.classic.gl_context"]
        elif getattr(module, "_MUJOCO_GL", None) != name:
            importlib.reload(module)
    except Exception as e:  # a missing library surfaces as ImportError, OSError or AttributeError
        raise RenderError(failure_message(name, e)) from e
    context = getattr(module, "GLContext", None)
    if context is None or context.__module__ != f"mujoco.{name}":
        cause = getattr(module, "_import_error", None) or ImportError(f"MuJoCo bound {context!r}, not mujoco.{name}")
        raise RenderError(failure_message(name, cause))
    _probe_context(context, name)


def _probe_context(context, name: str) -> None:
    """Create and free a 1x1 context: a library that imports but cannot make a context fails here, clearly."""
    class Probe(context):
        def __del__(self):  # a context whose creation failed half-way has nothing to free: no traceback
            try:
                super().__del__()
            except Exception:
                pass

    try:
        ctx = Probe(1, 1)
        try:
            ctx.make_current()
        finally:
            ctx.free()
    except Exception as e:  # PyOpenGL reports a missing library as NullFunctionError at the first call
        raise RenderError(failure_message(name, e)) from e
