"""The ``compliant-grasp`` command line (entry point :func:`main`): thin, parsing and printing only."""

from .interrupts import starting

with starting():  # a Ctrl-C while the command's modules load ends in one line, as during a command
    from .main import COMMANDS, main

__all__ = ["COMMANDS", "main"]
