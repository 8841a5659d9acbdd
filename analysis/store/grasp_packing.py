"""A stored grasp record read back: the inverse of ``GraspResult.to_json`` and of the push fingers' JSON.

The grasp table keeps each trial's grasp tests as their ``to_json`` data (full
precision); these functions rebuild the frozen records from it, so theory and
the evaluation read the tests as the engine returned them.
"""

from __future__ import annotations

import math

from compliant_grasp.models import (
    ClosedContact, ClosedFinger, ClosedGrasp, ContactPoint, ContactSite, Ending, Finger, FingerResult, GraspOptions,
    GraspResult, HoldResult, HoldVerdict, Status,
)

_SITE = {s.value: s for s in ContactSite}


def _nan(v) -> float:
    return math.nan if v is None else float(v)


def push_finger(finger: Finger, data: dict) -> FingerResult:
    """A push finger from its stored JSON (no path): enough to classify it under any closure reading."""
    return FingerResult(finger, Ending(data["ending"]), _SITE[data["first_contact"]], _nan(data["yc0"]),
                        _nan(data["travel"]), _nan(data["th1"]), _nan(data["th2"]),
                        tuple(ContactPoint(_SITE[s], x, y, b) for s, x, y, b in data["contacts"]),
                        status=Status(data["status"]))


def _closed(data: dict) -> ClosedGrasp:
    contacts = tuple(ClosedContact(Finger(c["finger"]) if c["finger"] else None, c["site"], (c["x"], c["y"]),
                                   (c["nx"], c["ny"]), c["force"]) for c in data["contacts"])
    fingers = tuple(ClosedFinger(Finger(f["finger"]), math.radians(f["theta1_deg"]), math.radians(f["theta2_deg"]),
                                 f["gripping"], f["at_range"]) for f in data["fingers"])
    return ClosedGrasp(tuple(data["centre"]), data["r"], contacts, Ending(data["push_ending"]), data["travel"], fingers)


def _hold(data: dict) -> HoldResult:
    inf = lambda v: math.inf if v is None else float(v)  # noqa: E731  (None: held to the ramp's end)
    return HoldResult(tuple(math.radians(a) for a in data["angles_deg"]), tuple(data["displacement_form"]),
                      tuple(data["displacement_force"]), tuple(data["held_form"]), tuple(data["held_force"]),
                      HoldVerdict(data["verdict"]), tuple(inf(s) for s in data["strength"]), inf(data["strength_min"]))


def grasp_result(data: dict, design, obj, scenario) -> GraspResult:
    """A GraspResult from its ``to_json`` data and the trial's parameters."""
    capture = tuple(ContactPoint(_SITE[c["link"]], c["x"], c["y"], math.radians(c["beta_deg"]))
                    for c in data["capture"])
    return GraspResult(design, obj, scenario, Finger(data["finger"]), Ending(data["push_ending"]), capture,
                       _closed(data["closed"]) if data.get("closed") else None,
                       _hold(data["hold"]) if data.get("hold") else None, GraspOptions(**data["options"]),
                       Status(data["status"]), data.get("message", ""))
