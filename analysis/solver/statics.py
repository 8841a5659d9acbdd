"""The quasi-static equations of one finger in full, plain form (problem.md sections 1 and 2).

The compiled kernel (:mod:`.kernel`) reduces each contact state to one unknown;
this module writes the same physics without reductions, as residuals of the
configuration (th1, th2), the contact point and the contact force, so that any
recorded step can be audited and the reference stepper (:mod:`.reference`) can
solve them directly.

Everything is for the right finger in its grasper frame (base at the origin),
lengths in link lengths, angles in radians, forces per unit k2. The object's
centre after travel y is ``C = (xc, yc0 - y)`` and moves with velocity
``(0, -1)`` per unit travel. ``n`` is the unit normal from the centre to the
contact, ``t = rot90(n)``; ``F = f_n n + f_t t`` is the force on the finger.
"""

from __future__ import annotations

import math

import numpy as np

from compliant_grasp.models import ContactState, FingerDesign

TIP_STATES = (ContactState.TIP_STICK, ContactState.TIP_SLIDE)
LINK2_STATES = (ContactState.LINK2_ROLL, ContactState.LINK2_SLIDE)
LINK1_STATES = (ContactState.LINK1_ROLL, ContactState.LINK1_SLIDE)


def joints(design: FingerDesign, th1: float, th2: float):
    """Joint 2 and the tip [l], each shape (2,), and the absolute link angles a1, a2 [rad]."""
    a1 = design.phi1 + th1
    a2 = a1 + design.phi2 + th2
    j = np.array([math.cos(a1), math.sin(a1)])
    return j, j + np.array([math.cos(a2), math.sin(a2)]), a1, a2


def cross(a, b) -> float:
    """The z component of a x b for plane vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


def contact_frame(point, centre, r: float):
    """(n, t): the unit normal from the centre to the contact and t = rot90(n), each shape (2,)."""
    n = (np.asarray(point, float) - np.asarray(centre, float)) / r
    return n, np.array([-n[1], n[0]])


def torque_residual(design: FingerDesign, th1: float, th2: float, point, force, link: int) -> np.ndarray:
    """Spring torques minus the contact force's moments, shape (2,) [per unit k2].

    The contact force F acts at point, on link 1 or 2: the finger Jacobian's
    transpose gives its joint torques, (P x F)_z about the base and
    ((P - J) x F)_z about joint 2 for a point on link 2 (zero for link 1).
    """
    j, _, _, _ = joints(design, th1, th2)
    p = np.asarray(point, float)
    tau1 = cross(p, force)
    tau2 = cross(p - j, force) if link == 2 else 0.0
    return np.array([design.k_ratio * th1 - tau1, th2 - tau2])


def geometry_residual(design: FingerDesign, th1: float, th2: float, point, centre, r: float,
                      state: ContactState) -> float:
    """How far the contact is from its geometric constraint [l] (0 when it holds).

    Tip states: the contact is the tip and lies on the circle. Link states: the
    contact lies on the link's segment and the link is tangent to the circle
    there (the centre is r from the contact along the link's inward normal).
    """
    j, tip, a1, a2 = joints(design, th1, th2)
    p = np.asarray(point, float)
    c = np.asarray(centre, float)
    if state in TIP_STATES:
        return float(max(np.linalg.norm(p - tip), abs(np.linalg.norm(p - c) - r)))
    base, angle = (j, a2) if state in LINK2_STATES else (np.zeros(2), a1)
    u = np.array([math.cos(angle), math.sin(angle)])
    inward = np.array([-u[1], u[0]])
    s = float(np.dot(p - base, u))
    off_segment = max(0.0, -s, s - 1.0)
    off_line = abs(cross(u, p - base))
    return float(max(off_segment, off_line, np.linalg.norm(p + r * inward - c)))


def material_velocity(design: FingerDesign, th1, th2, dth1: float, dth2: float, point, link: int) -> np.ndarray:
    """Velocity of the finger's material point at point [l per unit travel] for joint rates dth1, dth2.

    The finger turns about the base at dth1 and link 2 about joint 2 at dth2
    more: v = dth1 z x P, plus dth2 z x (P - J) on link 2.
    """
    j, _, _, _ = joints(design, th1, th2)
    p = np.asarray(point, float)
    v = dth1 * np.array([-p[1], p[0]])
    if link == 2:
        v = v + dth2 * np.array([-(p[1] - j[1]), p[0] - j[0]])
    return v


def link_of(state: ContactState) -> int:
    """The link a contact state loads: 1 for link-1 states, else 2 (the tip is link 2's end)."""
    return 1 if state in LINK1_STATES else 2


def link1_closed_form(design: FingerDesign, r: float, xc: float, yc: float):
    """Contact on link 1 in closed form: (th1 [rad], th2 = 0, s1 [l], f_n [per unit k2]).

    Link 1 is the tangent from the base to the circle, a1 = atan2(yc, xc) -
    asin(r / |C|), with the contact s1 = sqrt(|C|^2 - r^2) along it; nothing
    loads joint 2, so th2 = 0; the base balance k1 th1 = -s1 f_n gives f_n
    (friction along link 1 passes through the base).
    """
    rc = math.hypot(xc, yc)
    a1 = math.atan2(yc, xc) - math.asin(r / rc)
    s1 = math.sqrt(rc * rc - r * r)
    th1 = a1 - design.phi1
    return th1, 0.0, s1, -design.k_ratio * th1 / s1


def spring_energy(design: FingerDesign, th1, th2):
    """Spring energy per unit k2: (k1/k2 th1^2 + th2^2) / 2."""
    return 0.5 * (design.k_ratio * np.asarray(th1) ** 2 + np.asarray(th2) ** 2)
