"""Which code a stored row of each backend comes from: each backend names its own result-deciding source.

The store asks the backends (it never lists their files): a row whose version
differs from :func:`version_of` its backend is never reused. Names the store
also caches under (``convergence``: the engine's convergence study) follow the
module that computes them; any other name (a test's fake backend) carries the
package version and the hash of ``models/``.
"""

from __future__ import annotations

import functools

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.models import source_version
from compliant_grasp.sim import convergence, mjwarp

_VERSIONS = {"analytic": solver.code_version, "engine": sim.code_version, "convergence": convergence.code_version,
             mjwarp.BACKEND: mjwarp.code_version}


@functools.lru_cache(maxsize=None)
def version_of(backend: str) -> str:
    """The version string stored with (and keying) a backend's rows: ``<package version>+<source hash>``."""
    return _VERSIONS.get(backend, source_version)()
