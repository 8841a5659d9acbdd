"""Versions of results: the package version plus a hash of the source files a result depends on.

A backend names its own result-deciding files (:func:`compliant_grasp.sim.code_version`,
:func:`compliant_grasp.analysis.solver.code_version`); this package's files are
always part of the hash, since both backends decide their results through it.
Stored rows carry the version, so a row from older code is never reused.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from importlib.metadata import version as _dist_version
from pathlib import Path

_MODELS = Path(__file__).resolve().parent


def package_version() -> str:
    """The installed compliant-grasp version."""
    return _dist_version("compliant-grasp")


def source_version(sources: Iterable[Path | str] = ()) -> str:
    """``<package version>+<12 hex digits>``: a sha256 over ``models/`` and the given files or folders.

    sources: files, or folders whose ``*.py`` files count; each file is hashed
        with its name, in sorted order within a folder.
    """
    digest = hashlib.sha256()
    for part in (_MODELS, *sources):
        here = Path(part)
        if not here.exists():
            raise FileNotFoundError(f"version source {here} does not exist")
        for f in sorted(here.glob("*.py")) if here.is_dir() else [here]:
            digest.update(f.name.encode() + b"\0" + f.read_bytes())
    return f"{package_version()}+{digest.hexdigest()[:12]}"
