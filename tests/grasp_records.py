"""Hand-made grasp records with known answers for the evaluation tests (never shipped).

Contacts are placed on a disc of radius R about CENTRE, far from the fingers'
links (at their rest pose) and from the robot face unless a test moves it, and
given by contact angle in their finger's own frame (problem.md section 3.1).
The hold's per-direction flags default to theory's own per-direction answers,
so a record is consistent unless a test says otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from compliant_grasp.models import (
    ClosedContact, ClosedFinger, ClosedGrasp, ContactPoint, ContactSite, Ending, Finger, FingerDesign, GraspObject,
    GraspOptions, GraspResult, HoldResult, Scenario, Status, verdict_of,
)
from compliant_grasp.models.grasp_theory import directions_resisted

CENTRE, R = (0.0, 5.0), 0.9
DESIGN = FingerDesign(30.0, 30.0, 0.1)
OPTIONS = GraspOptions()


def contact(finger: Finger | None, beta_deg: float, force: float = 1.0, centre=CENTRE, site="link2") -> ClosedContact:
    """A contact at angle beta in its finger's own frame (the face: finger None, beta taken as a right one)."""
    b = math.radians(beta_deg)
    sx = -1.0 if finger is Finger.LEFT else 1.0
    out = np.array([sx * math.sin(b), -math.cos(b)])
    point = np.asarray(centre, float) + R * out
    return ClosedContact(finger, "face" if finger is None else site, (float(point[0]), float(point[1])),
                         (float(-out[0]), float(-out[1])), force)


def record(contacts, mu: float = 2.0, verdict: str | None = None, strength: float = 1.0, capture_deg=(20.0, 60.0),
           ending: Ending = Ending.TWO_POINT, finger: Finger = Finger.RIGHT, centre=CENTRE, displacement=None,
           held_form=None, held_force=None) -> GraspResult:
    """A judged grasp record. verdict forces the engine's verdict (and its per-direction flags with it:
    every direction held for form / force, the theory's flags otherwise, the first direction let go for none)."""
    contacts = tuple(contacts)
    angles = OPTIONS.angles
    points = np.array([c.point for c in contacts], float).reshape(-1, 2)
    normals = np.array([c.normal for c in contacts], float).reshape(-1, 2)
    form = directions_resisted(points, normals, centre, R, 0.0, angles) if contacts else np.zeros(len(angles), bool)
    force = directions_resisted(points, normals, centre, R, mu, angles) if contacts else np.zeros(len(angles), bool)
    if verdict == "form":
        form = force = np.ones(len(angles), bool)
    elif verdict == "force":
        force = np.ones(len(angles), bool)
        form = form.copy()
        form[0] = False if form.all() else form[0]
    elif verdict == "none":
        force = force.copy()
        force[0] = False
        form = form & force
    form = tuple(bool(x) for x in (form if held_form is None else held_form))
    force = tuple(bool(x) for x in (force if held_force is None else held_force))
    far, near = 10.0 * OPTIONS.hold_distance, 1e-4
    disp = displacement or (tuple(near if h else far for h in form), tuple(near if h else far for h in force))
    hold = HoldResult(tuple(float(a) for a in angles), disp[0], disp[1], form, force, verdict_of(form, force),
                      tuple([strength] * len(angles)), strength)
    fingers = (ClosedFinger(Finger.RIGHT, 0.0, 0.0, True, False), ClosedFinger(Finger.LEFT, 0.0, 0.0, True, False))
    closed = ClosedGrasp(tuple(float(x) for x in centre), R, contacts, ending, 0.5, fingers)
    capture = tuple(ContactPoint(ContactSite.LINK2, 0.0, 0.0, math.radians(b)) for b in capture_deg)
    return GraspResult(DESIGN, GraspObject(R, float(centre[0])), Scenario(mu=mu), finger, ending, capture, closed,
                       hold, OPTIONS)


def failed() -> GraspResult:
    """An engine failure: no closed state, no hold."""
    return GraspResult(DESIGN, GraspObject(R, 0.0), Scenario(), Finger.RIGHT, Ending.TWO_POINT, (), None, None,
                       OPTIONS, Status.ERROR, "close: the simulation diverged")


def wedge(alpha_deg: float, **kw) -> GraspResult:
    """The two fingers touching the disc at +-alpha from its bottom (one contact each)."""
    return record([contact(Finger.RIGHT, alpha_deg), contact(Finger.LEFT, alpha_deg)], **kw)
