"""The analytic close of both fingers on the fixed object (problem.md section 8.7): the kernel's
:func:`.kernel.close.close_finger` on each finger, read into the grasp records of :mod:`compliant_grasp.models.grasp`.

:func:`close_grasp` starts from both fingers' deflections where the push left
them and returns the closed configuration: a :class:`ClosedGrasp` (the same
record the engine's close writes, so the closure theory judges both alike)
and, per finger, how its close ended and what happened on the way
(:class:`FingerClose`). The left finger is the mirror image of a right finger
facing the object at -xc (problem.md section 1.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import ClosedContact, ClosedFinger, ClosedGrasp, Ending, Finger, FingerDesign
from compliant_grasp.models.grasp_mjcf import A1_MAX, FOLD_MIN

from .kernel import P_CY, P_PHI1, P_PHI2, P_XC, params
from .kernel import close as kc

FACE_TOUCH = 1e-3  # the object touches the robot face where its lowest point is this close to it [l]
TOUCH_GAP = 1e-7  # a link this close to the object at rest touches it (force 0 where the statics need none) [l]
RANGE_TOL = 1e-6  # a joint within this of its range end sits at it [rad]
CODES = {kc.CLOSE_REST: "rest", kc.CLOSE_BLOCKED: "blocked", kc.CLOSE_ENDLESS: "endless"}
SITES = {kc.C_LINK1: "link1", kc.C_LINK2: "link2"}


@dataclass(frozen=True)
class FingerClose:
    """How one finger's analytic close ended.

    ending: 'rest' (the closed state, an equilibrium), 'blocked' (no admissible motion and no rest: the close
        cannot go on) or 'endless' (no rest within the kernel's step limit).
    theta1, theta2: the closed deflections [rad] (the left finger's its own, mirrored).
    contacts: the finger's contacts on the object at rest (every link within the touch band), with their normal
        forces [k2 / l]: of the forces that hold the finger (statically indeterminate with two contacts), the
        least in total; 0 on a touching link that this distribution does not load.
    range_force: the stops' torques at rest, (joint 1, joint 2) [k2 rad]: nonzero where a joint presses on a
        range end.
    steps, touches, lifts: the close's steps, the constraints met (contacts and range ends) and the contacts lost
        on the way; ambiguous: steps at which more than one motion was admissible (the first was taken);
        rest_or_move: at rest, a motion was admissible too (rest was taken: problem.md section 8.7).
    """

    finger: Finger
    ending: str
    theta1: float
    theta2: float
    contacts: tuple[ClosedContact, ...]
    range_force: tuple[float, float]
    steps: int
    touches: int
    lifts: int
    ambiguous: int
    rest_or_move: bool = False

    @property
    def presses_range(self) -> bool:
        """Whether a joint presses on a range end at rest."""
        return any(abs(f) > 0.0 for f in self.range_force)


def finger_params(design: FingerDesign, r: float, centre, mu: float, grip_torque: float, finger: Finger):
    """The close's parameter array of one finger, as a right finger (the left one faces the object at -xc).

    The object lies on the robot face, never in it: a centre below r (an engine's soft contact with the face)
    is taken at r.
    """
    xc = centre[0] if finger is Finger.RIGHT else -centre[0]
    p = params(design.phi1, design.phi2, design.k_ratio, r, xc, mu)
    return kc.close_params(p, grip_torque, A1_MAX, FOLD_MIN, max(float(centre[1]), r))


def _contacts(out: np.ndarray, q: np.ndarray, finger: Finger, theta, band: float) -> tuple[ClosedContact, ...]:
    found = []
    jac = np.zeros(6)
    cx, cy = q[P_XC], q[P_CY]
    for k, site in SITES.items():
        fn = float(out[kc.O_F + 2 * k])
        if fn <= 0.0 and kc.constraint_gap(k, theta[0], theta[1], q) >= band:
            continue
        kc.constraint_rows(k, theta[0], theta[1], q, jac)
        px, py = float(jac[4]), float(jac[5])
        if k == kc.C_LINK2 and math.hypot(px - _tip(q, theta)[0], py - _tip(q, theta)[1]) < 1e-9:
            site = "tip"
        nx, ny = cx - px, cy - py
        d = math.hypot(nx, ny)
        sx = -1.0 if finger is Finger.LEFT else 1.0
        found.append(ClosedContact(finger, site, (sx * px, py), (sx * nx / d, ny / d), fn))
    return tuple(found)


def _tip(q, theta):
    a1 = q[P_PHI1] + theta[0]
    a2 = a1 + q[P_PHI2] + theta[1]
    return math.cos(a1) + math.cos(a2), math.sin(a1) + math.sin(a2)


def close_finger(design: FingerDesign, r: float, centre, mu: float, grip_torque: float, theta,
                 finger: Finger = Finger.RIGHT, trace_rows: int = 0, touch_band: float = TOUCH_GAP):
    """One finger's analytic close from deflections theta (th1, th2) [rad] with the object's centre fixed at
    centre (x, y) [l]. Returns (FingerClose, trace (steps, 3): th1, th2, constraint followed, -1 free).

    touch_band: a link this close to the object at rest is listed as a contact (force 0 where the statics load
    it not) [l]; the engine lists the links inside its touch_margin the same way.
    """
    q = finger_params(design, r, centre, mu, grip_torque, finger)
    out = np.zeros(kc.NO)
    trace = np.zeros((trace_rows, 3))
    code = kc.close_finger(float(theta[0]), float(theta[1]), q, out, trace)
    th = (float(out[kc.O_TH1]), float(out[kc.O_TH2]))
    rng = (float(out[kc.O_F + 2 * kc.C_FACE] - out[kc.O_F + 2 * kc.C_UPRIGHT]),
           float(out[kc.O_F + 2 * kc.C_BACK] - out[kc.O_F + 2 * kc.C_FOLD]))
    result = FingerClose(finger, CODES[int(code)], th[0], th[1], _contacts(out, q, finger, th, touch_band), rng,
                         int(out[kc.O_STEPS]), int(out[kc.O_TOUCHES]), int(out[kc.O_LIFTS]),
                         int(out[kc.O_AMBIGUOUS]), bool(out[kc.O_REST_OR_MOVE]))
    return result, trace[:min(trace_rows, result.steps)]


def joint_at_range(design: FingerDesign, theta) -> bool:
    """Whether a joint sits at the end of its range (the engine's test, sim.grasp_phases.at_range)."""
    a1, bend = design.phi1 + theta[0], design.phi2 + theta[1]
    return bool(a1 <= RANGE_TOL or a1 >= A1_MAX - RANGE_TOL or bend >= math.pi - FOLD_MIN - RANGE_TOL
                or bend <= -math.pi + FOLD_MIN + RANGE_TOL)


def close_grasp(design: FingerDesign, r: float, centre, mu: float, grip_torque: float, theta_right, theta_left,
                push_ending: Ending = Ending.TWO_POINT, travel: float = 0.0, touch_band: float = TOUCH_GAP):
    """Both fingers' analytic close from their pushed deflections; returns (ClosedGrasp, (right, left) FingerClose).

    The closed grasp's contacts are both fingers' contacts at rest and the robot face where the object's lowest
    point lies within FACE_TOUCH (or touch_band) of it (the object is fixed there: its force is not part of the fingers'
    statics and is recorded as 0).
    """
    closes = tuple(close_finger(design, r, centre, mu, grip_torque, th, f, touch_band=touch_band)[0]
                   for f, th in ((Finger.RIGHT, theta_right), (Finger.LEFT, theta_left)))
    contacts = [c for fc in closes for c in fc.contacts]
    if centre[1] - r < max(FACE_TOUCH, touch_band):
        contacts.append(ClosedContact(None, "face", (float(centre[0]), float(centre[1] - r)), (0.0, 1.0), 0.0))
    fingers = tuple(ClosedFinger(fc.finger, fc.theta1, fc.theta2, bool(fc.contacts),
                                 joint_at_range(design, (fc.theta1, fc.theta2))) for fc in closes)
    closed = ClosedGrasp((float(centre[0]), float(centre[1])), float(r), tuple(contacts), push_ending,
                         float(travel), fingers)
    return closed, closes


__all__ = ["FACE_TOUCH", "FingerClose", "close_finger", "close_grasp", "finger_params", "joint_at_range"]
