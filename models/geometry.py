"""Finger kinematics and contact angles (problem.md section 1), in link lengths and radians.

Everything is written for the right finger; the left finger is its mirror image
in the y axis, so a left-finger quantity is the right-finger one with x negated.
"""

from __future__ import annotations

import math

import numpy as np

from .params import FingerDesign


def link_angles(design: FingerDesign, th1, th2):
    """Absolute link angles from +x [rad]: ``a1 = phi1 + th1``, ``a2 = phi1 + phi2 + th1 + th2``.

    th1, th2: joint deflections [rad], scalars or arrays of one shape.
    """
    a1 = design.phi1 + np.asarray(th1, dtype=float)
    return a1, a1 + design.phi2 + np.asarray(th2, dtype=float)


def right_finger_points(design: FingerDesign, th1=0.0, th2=0.0):
    """Joint 2 and tip of the right finger [l], each of shape (..., 2) for th of shape (...)."""
    a1, a2 = link_angles(design, th1, th2)
    ll = design.link_length
    joint2 = ll * np.stack([np.cos(a1), np.sin(a1)], axis=-1)
    tip = joint2 + ll * np.stack([np.cos(a2), np.sin(a2)], axis=-1)
    return joint2, tip


def mirror_x(points):
    """Mirror points of shape (..., 2) in the y axis (right finger to left finger and back)."""
    p = np.array(points, dtype=float, copy=True)
    p[..., 0] *= -1.0
    return p


BETA_MIN = -0.5 * math.pi  # [rad]: a right finger's contact angles lie in [BETA_MIN, BETA_MIN + 2 pi)


def unwrap_beta(beta: float) -> float:
    """A contact angle [rad] in the right finger's range [-90, 270) deg, never wrapped to (-180, 180].

    A right finger touches the object from its own side or, with link 2
    driven past vertical (link-1 policy ``actuate``), from above it: a link of
    absolute angle ``a`` in (-90, 270) deg touches at ``beta = a`` exactly, so
    the angle is taken in the window that holds every link angle, and a tip
    contact's angle is then continuous with link 2's (problem.md section 3).
    """
    b = float(beta)
    if BETA_MIN <= b < BETA_MIN + 2.0 * math.pi:
        return b  # already in the window: unchanged to the last bit
    b = math.fmod(b - BETA_MIN, 2.0 * math.pi)
    if b < 0.0:
        b += 2.0 * math.pi
    return b + BETA_MIN


def contact_beta(point, centre) -> float:
    """Angle of a contact point around the object's centre [rad], right-finger frame, in [-90, 270) deg.

    Measured from the direction -y (towards the robot face), positive towards
    +x (the right finger's side), so that ``point = centre + r (sin b, -cos b)``.
    For a contact along a link of absolute angle ``a`` this is ``a``.
    """
    dx = float(point[0]) - float(centre[0])
    dy = float(point[1]) - float(centre[1])
    return unwrap_beta(math.atan2(dx, -dy))


def rest_reach(design: FingerDesign) -> float:
    """The largest x reached by the rest-pose right finger [l] (base, joint 2 or tip)."""
    joint2, tip = right_finger_points(design)
    return float(max(0.0, joint2[0], tip[0]))
