"""The analytic solver's code version: the package version and a hash of the source its results depend on."""

from __future__ import annotations

from pathlib import Path

from compliant_grasp.models import source_version

SOLVER = Path(__file__).resolve().parent


def code_version(root: Path = SOLVER) -> str:
    """``<package version>+<hash>`` over models/, the solver package at root and its compiled kernel (root/kernel)."""
    return source_version([root, root / "kernel"])
