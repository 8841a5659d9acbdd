"""The named readings of the paper's ambiguities (problem.md sections 2 to 4).

Each reading is an explicit option, never a buried constant: the link-1 policy
changes the push itself, the closure reading and the fingers option only
classify a recorded push.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from .errors import ParameterError


class Link1Policy(str, enum.Enum):
    """What happens after a first contact on link 1 (problem.md section 2, item 3)."""

    PUSH = "push"  # the push continues as for any other contact
    ACTUATE = "actuate"  # the robot stops and joint 2 closes inward until link 2 touches

    @classmethod
    def parse(cls, text: str) -> "Link1Policy":
        return _parse_enum(cls, text, "link1_policy")


class JamRule(str, enum.Enum):
    """What a push does where its quasi-static equilibrium branch ends (problem.md section 2, item 4)."""

    SNAP = "snap"  # the finger jumps along the vanishing-viscosity flow and the push goes on
    STOP = "stop"  # the push ends ``jammed`` where equilibrium is lost

    @classmethod
    def parse(cls, text: str) -> "JamRule":
        return _parse_enum(cls, text, "jam_rule")


class FingersOption(str, enum.Enum):
    """How the pushes of the two fingers combine (problem.md section 4)."""

    INDEPENDENT = "independent"  # each finger's push runs to its own end
    COMMON_STOP = "common_stop"  # the robot stops when the first finger's push ends

    @classmethod
    def parse(cls, text: str) -> "FingersOption":
        return _parse_enum(cls, text, "fingers")


def _parse_enum(cls, text, field):
    if isinstance(text, cls):
        return text
    try:
        return cls(text)
    except ValueError:
        choices = ", ".join(m.value for m in cls)
        raise ParameterError(f"{field}={text!r} is not valid; choose one of: {choices}") from None


@dataclass(frozen=True)
class ClosureReading:
    """The form-closure test in use (problem.md section 3).

    A two-point contact passes when ``max(beta) > beta_min`` and
    ``min(beta) < 90 deg``; ``beta_min=None`` is the paper's shorthand
    ``two_point`` (any two-point contact passes), ``beta_min=90`` is ``equator``.
    ``force`` (``friction=True``, no beta_min) passes when the contacts and
    their mirror image are force-closed at the scenario's mu.

    Attributes:
        beta_min_deg: threshold on the largest contact angle [deg], in [0, 90], or None.
        friction: the ``force`` reading: friction-cone closure of the mirrored contacts.
    """

    beta_min_deg: float | None = None
    friction: bool = False

    def __post_init__(self):
        b = self.beta_min_deg
        if b is not None and (not isinstance(b, (int, float)) or not math.isfinite(b) or not 0.0 <= b <= 90.0):
            raise ParameterError(f"closure beta_min={b!r} deg is out of range; valid: 0 <= beta_min <= 90")
        if self.friction is not False and self.friction is not True:
            raise ParameterError(f"closure friction={self.friction!r} must be True or False")
        if self.friction and b is not None:
            raise ParameterError(f"closure force takes no beta_min (got beta_min={b!r})")

    @property
    def name(self) -> str:
        """The reading's name as the CLI and the reports write it."""
        if self.friction:
            return "force"
        if self.beta_min_deg is None:
            return "two_point"
        if self.beta_min_deg == 90.0:
            return "equator"
        return f"beta_min={self.beta_min_deg:g}"

    @classmethod
    def parse(cls, text: "str | ClosureReading") -> "ClosureReading":
        """Parse ``two_point``, ``equator``, ``beta_min=B`` (B in degrees) or ``force``."""
        if isinstance(text, ClosureReading):
            return text
        t = str(text).strip()
        if t == "two_point":
            return cls(None)
        if t == "equator":
            return cls(90.0)
        if t == "force":
            return cls(None, friction=True)
        if t.startswith("beta_min="):
            try:
                value = float(t.split("=", 1)[1])
            except ValueError:
                value = float("nan")
            return cls(value)
        raise ParameterError(
            f"closure={text!r} is not valid; choose one of: two_point, equator, beta_min=B (0 <= B <= 90 deg), force"
        )


TWO_POINT = ClosureReading(None)
EQUATOR = ClosureReading(90.0)
FORCE = ClosureReading(None, friction=True)
