"""The argparse parser every subcommand uses: one line and exit 2 on a bad argument, defaults shown in help."""

from __future__ import annotations

import argparse
import enum
import re
import sys

from compliant_grasp.models import ClosureReading


def shown(value) -> str:
    """A default as the user types it: an option's value, numbers in %g, lists comma-separated."""
    if isinstance(value, enum.Enum):
        return str(value.value)
    if isinstance(value, ClosureReading):
        return value.name
    if isinstance(value, (tuple, list)):
        return ",".join(shown(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help that ends with each option's default, unless its text already states it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (not action.option_strings or action.required or action.default in (None, False, argparse.SUPPRESS)
                or "default" in text.lower()):
            return text
        return f"{text} (default: {shown(action.default).replace('%', '%%')})"


class Parser(argparse.ArgumentParser):
    """argparse that prints a single line and exits 2 on a bad argument; '-inf', '-1e308' are values, not options.
    Every option's help shows its default."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*a, **kw)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)
