"""The compiled quasi-static push of one right finger (problem.md sections 2 and 4), as a package of concepts.

- :mod:`.tables`: every code and every named slot of the kernel's arrays, and
  :func:`params`, the parameter array p every kernel function takes;
- :mod:`.geometry`: angles, inverse kinematics, closest points, and the one
  first-touch function that the approach (:func:`first_contact`) and a jump's
  next touch (:func:`next_touch`) both read;
- :mod:`.states`: the contact states, each with its equations, entry and exits;
- :mod:`.solve`: one state solved at a travel (Newton), and continued in substeps;
- :mod:`.continuation`: :func:`push`, the path in travel from event to event;
- :mod:`.jump` and :mod:`.flow`: jam rule 'snap', where a finger whose
  equilibrium is lost comes to rest;
- :mod:`.actuate`: link-1 policy 'actuate';
- :mod:`.close_modes` and :mod:`.close`: the analytic close (problem.md section 8.7), the grip torques
  driving both joints of a finger on the fixed object to rest;
- :mod:`.record`: the path record (one row a step, named columns) and the contacts.

Everything is scalar code compiled by numba (``cache=True``); the plain
reading of the same equations, in full residual form, is
:mod:`..statics`, and :mod:`..reference` steps a finger with it, slowly, to
cross-check this kernel.

The on-disk cache: numba checks a cached function against its own source
file only, so a function calling compiled code in another module would keep
the old callee after that module is edited. The cache therefore lives in a
folder named by the solver's code version (:func:`..version.code_version`, a
hash over every module of the solver and this package): any edit starts a
fresh cache. :data:`CACHE_DIR` is that folder, under ``$COMPLIANT_GRASP_NUMBA_CACHE``
(default: this package's ``__pycache__/numba``): ``NUMBA_CACHE_DIR`` is set to it
before numba is imported (or numba's configuration reloaded, where another
module imported numba first) while the kernel's functions are decorated, and
restored after, so other compiled code (the engine's detection) keeps numba's
own cache rule. A worker process that imports the kernel keys it the same way.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ..version import code_version

CACHE_ROOT_ENV = "COMPLIANT_GRASP_NUMBA_CACHE"


def cache_dir(root: Path | None = None) -> Path:
    """The numba cache folder of the solver whose package folder is root (default: this one)."""
    base = os.environ.get(CACHE_ROOT_ENV) or str(Path(__file__).resolve().parent / "__pycache__" / "numba")
    return Path(base) / (code_version(root) if root is not None else code_version())


def _reload_numba_config() -> None:
    """Make numba read NUMBA_CACHE_DIR again (where numba is imported already; else it reads it on import)."""
    if "numba" in sys.modules:
        sys.modules["numba"].core.config.reload_config()


CACHE_DIR = cache_dir()
os.environ[CACHE_ROOT_ENV] = str(CACHE_DIR.parent)  # worker processes key under the same root
_OUTER_CACHE_DIR = os.environ.get("NUMBA_CACHE_DIR")
os.environ["NUMBA_CACHE_DIR"] = str(CACHE_DIR)
_reload_numba_config()

# numba fixes a function's cache folder where it is decorated: every kernel function is decorated here
from .close import close_finger  # noqa: E402,F401
from .continuation import REVERSAL_PROBE, push  # noqa: E402
from .flow import flow  # noqa: E402
from .geometry import first_contact, gap, next_touch  # noqa: E402
from .jump import CHATTER, CHATTER_TRAVEL  # noqa: E402
from .tables import *  # noqa: E402,F401,F403
from .tables import params  # noqa: E402

# other compiled code (the engine's detection) keeps numba's own cache rule
if _OUTER_CACHE_DIR is None:
    del os.environ["NUMBA_CACHE_DIR"]
else:
    os.environ["NUMBA_CACHE_DIR"] = _OUTER_CACHE_DIR
_reload_numba_config()
