"""Why an engine push ended: one code per ending message, decoded through one table.

:mod:`.detect` records a code (its ``MSG_*`` constants, the values of
:class:`EngineEnding`) for every push; :data:`ENDING_MESSAGES` gives each code
its :class:`~compliant_grasp.models.Ending` and the text every result carries.
"""

from __future__ import annotations

import enum

from compliant_grasp.models import Ending, EngineOptions, FingerDesign

from . import detect

RELEASE_TRAVEL = 0.02  # travel without contact after which a contact counts as lost [l]


class EngineEnding(enum.IntEnum):
    """Why an engine push ended: detect's MSG_* codes, keys of ENDING_MESSAGES."""

    TWO_POINT = detect.MSG_TWO_POINT
    A1_LIMIT = detect.MSG_A1_LIMIT
    FACE = detect.MSG_FACE
    PRESSED_AT_BASE = detect.MSG_PRESSED_AT_BASE
    LOST = detect.MSG_LOST
    PASSED = detect.MSG_PASSED
    CLOSED_PAST = detect.MSG_CLOSED_PAST
    DRIVE_JAM = detect.MSG_DRIVE_JAM
    MOTOR_JAM = detect.MSG_MOTOR_JAM
    FACE_FIRST = detect.MSG_FACE_FIRST
    NEVER_TOUCHES = detect.MSG_NEVER_TOUCHES


# each engine ending's outcome and message ({release}: RELEASE_TRAVEL [l]; {jam}: jam_force [k2/l])
ENDING_MESSAGES = {
    EngineEnding.TWO_POINT: (Ending.TWO_POINT, "two-point contact"),
    EngineEnding.A1_LIMIT: (Ending.DEFLECTION_LIMIT, "the finger reached the robot face (joint 1's range: "
                                                     "phi1 + th1 <= limit_tol)"),
    EngineEnding.FACE: (Ending.DEFLECTION_LIMIT, "the object, touching the finger, reached the robot face"),
    EngineEnding.PRESSED_AT_BASE: (Ending.DEFLECTION_LIMIT,
                                   "the object, pressed onto link 1 as the contact runs into the base joint, "
                                   "stopped just short of the robot face: the base drive reached jam_force={jam:g} "
                                   "k2/l (the force needed grows without bound there)"),
    EngineEnding.LOST: (Ending.RELEASED, "released: no contact for {release:g} l of travel"),
    EngineEnding.PASSED: (Ending.RELEASED, "released: the object passed the finger on the outside"),
    EngineEnding.CLOSED_PAST: (Ending.RELEASED, "released: link 2 closed past link 1 without touching the object "
                                                "(link-1 policy 'actuate')"),
    EngineEnding.DRIVE_JAM: (Ending.JAMMED, "jammed: the base drive reached jam_force={jam:g} k2/l"),
    EngineEnding.MOTOR_JAM: (Ending.JAMMED, "jammed: the joint-2 motor needed more than jam_force={jam:g} k2 "
                                            "(link-1 policy 'actuate')"),
    EngineEnding.FACE_FIRST: (Ending.NO_CONTACT, "the object reaches the robot face before touching the finger"),
    EngineEnding.NEVER_TOUCHES: (Ending.NO_CONTACT, "the object never touches the finger"),
}


def ending_message(code: EngineEnding, engine: EngineOptions, design: FingerDesign) -> tuple[Ending, str]:
    """An engine ending's outcome and message, with the degenerate-design note of the analytic side."""
    ending, text = ENDING_MESSAGES[code]
    text = text.format(release=RELEASE_TRAVEL, jam=engine.jam_force)
    if design.degenerate:
        text = f"{text} (degenerate design {design.degenerate}: tiny perturbations can change the outcome)"
    return ending, text
