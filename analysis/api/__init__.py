"""compliant_grasp: the testbed's entry points for Python and notebooks.

>>> import compliant_grasp as cg
>>> cg.trial(25, 45, k_ratio=0.1, r=0.9, xc=0.4, backend="engine")      # one trial, both fingers
>>> cg.xcmax(25, 45, k_ratio=0.1, r=0.9, backend="analytic")            # the workspace (xc)max of a design
>>> cg.sweep("demo.sqlite", phi_step=15, backend="analytic")            # a design grid into a result store
>>> cg.read_store("demo.sqlite", as_arrays=True)                         # the store as records or arrays

Angles in degrees, lengths in link lengths. The layers themselves are the subpackages
(:mod:`compliant_grasp.models`, :mod:`.sim`, :mod:`.analysis`, :mod:`.videos`).

Every import of a subpackage runs this file first, so the entry points load on first use (PEP 562
``__getattr__``): importing :mod:`compliant_grasp.models` must not load MuJoCo, numba and the report.
"""

from importlib import import_module
from importlib.metadata import version as _distribution_version

__version__ = _distribution_version("compliant-grasp")

_ENTRY_POINTS = ("trial", "xcmax", "sweep", "read_store", "Trial", "Scan", "Sweep")
__all__ = ["__version__", *_ENTRY_POINTS]


def __getattr__(name: str):
    if name in _ENTRY_POINTS:
        return getattr(import_module(f"{__name__}.entry"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
