"""The integer codes the two compiled backends write, and how both decode them into the shared vocabularies.

The analytic kernel (``analysis/solver/kernel/``) and the engine's detection
(``sim/detect.py``) are numba code and record contact states, contact sites
and endings as integers; their module constants must equal these codes (a test
checks both against this table), and both sides decode through
:func:`state_of`, :func:`site_of` and :func:`ending_of`, never by position.
"""

from __future__ import annotations

import enum

import numpy as np

from .outcomes import ContactSite, ContactState
from .results import Ending


class StateCode(enum.IntEnum):
    """A :class:`ContactState` as the compiled code writes it."""

    FREE = 0
    TIP_STICK = 1
    TIP_SLIDE = 2
    LINK2_ROLL = 3
    LINK2_SLIDE = 4
    LINK1_ROLL = 5
    LINK1_SLIDE = 6
    ACTUATE = 7
    TWO_POINT = 8


class SiteCode(enum.IntEnum):
    """A :class:`ContactSite` as the compiled code writes it."""

    LINK1 = 0
    LINK2 = 1
    TIP = 2
    NONE = 3


class EndingCode(enum.IntEnum):
    """An :class:`Ending` as the compiled code writes it."""

    TWO_POINT = 0
    DEFLECTION_LIMIT = 1
    RELEASED = 2
    JAMMED = 3
    NO_CONTACT = 4


def state_of(code: int) -> ContactState:
    return ContactState[StateCode(int(code)).name]


# ContactState by code value: the codes are 0 .. len(StateCode) - 1 (tests/test_codes.py)
_STATE_BY_CODE = tuple(ContactState[StateCode(c).name] for c in range(len(StateCode)))


def states_of(codes) -> tuple[ContactState, ...]:
    """:func:`state_of` of every code of a sequence (a recorded path's state column), by one table lookup each."""
    values = np.asarray(codes).astype(np.int64).tolist()
    if values and not 0 <= min(values) <= max(values) < len(_STATE_BY_CODE):
        raise ValueError(f"state codes outside 0..{len(_STATE_BY_CODE) - 1}: {min(values)}..{max(values)}")
    return tuple(map(_STATE_BY_CODE.__getitem__, values))


def site_of(code: int) -> ContactSite:
    return ContactSite[SiteCode(int(code)).name]


def ending_of(code: int) -> Ending:
    return Ending[EndingCode(int(code)).name]


def state_code(state: ContactState) -> int:
    return int(StateCode[state.name])
