"""The one table of bounds on every number a user gives: the parameter groups and the CLI both read it.

Lengths are in link lengths l, angles in degrees, speeds in l/s, times in s.
Beyond these bounds a trial is outside the grasper's reach (``r``, ``xc``),
the springs' ratio is degenerate (``k_ratio``), a push or a scan would need
more steps than fit in memory or time (``push_speed``, ``fast_speed``,
``timestep``, ``xc_step``), or the value has no meaning (a negative friction).
A value inside them is solved by both backends; a value outside raises
:class:`ParameterError` naming the field and the range, in the API and on the
command line alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ParameterError


@dataclass(frozen=True)
class Bound:
    """A closed interval [low, high] (open at low where ``open_low``), in ``unit``."""

    low: float
    high: float
    unit: str = ""
    open_low: bool = False

    def holds(self, value) -> bool:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            return False
        return (value > self.low if self.open_low else value >= self.low) and value <= self.high

    def text(self, name: str = "value") -> str:
        """The range as a message shows it, e.g. ``0.001 <= r <= 4 l``."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.low:g} {'<' if self.open_low else '<='} {name} <= {self.high:g}{unit}"

    def check(self, owner: str, name: str, value) -> float:
        """value as a float, or ParameterError naming ``owner.name``, the value and the range."""
        if not self.holds(value):
            label = f"{owner}.{name}" if owner else name
            raise ParameterError(f"{label}={value!r} is out of range; valid: {self.text(label)}")
        return float(value)


BOUNDS: dict[str, Bound] = {
    "r": Bound(1e-3, 4.0, "l"),            # object radius
    "xc": Bound(-10.0, 10.0, "l"),         # object centre from the centreline
    "k_ratio": Bound(1e-3, 1e3),           # k1/k2
    "mu": Bound(0.0, 10.0),                # Coulomb friction
    "xc_step": Bound(1e-3, 0.5, "l"),      # a sweep grid's xc step: a paper grid of at most ~10^7 trials
    "scan_step": Bound(1e-6, 0.5, "l"),    # one design's xc scan (xcmax, the optimum's refinement)
    "push_speed": Bound(1e-3, 10.0, "l/s"),
    "fast_speed": Bound(1e-2, 2.0, "l/s"),  # the multi-fidelity scan's fast pass
    "timestep": Bound(1e-6, 0.1, "s"),
}


def bound(name: str) -> Bound:
    """The bound of a named quantity (a key of :data:`BOUNDS`)."""
    return BOUNDS[name]
