"""The ``compliant-grasp`` command line (entry point :func:`main`): thin, parsing and printing only."""

from .main import COMMANDS, main

__all__ = ["COMMANDS", "main"]
