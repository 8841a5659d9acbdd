"""Link-1 policy 'actuate' (problem.md section 2): at a first contact on link 1 the robot stops and joint 2 turns."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .geometry import wrap
from .record import contact, record
from .tables import (
    ACTUATE, END_TWO_POINT, I_ENDING, I_MESSAGE, I_NCONTACTS, MSG_ACTUATED, NSOL, P_PHI1, P_PHI2, P_R, P_XC,
    P_YC0, PATH_STATE, PX, PY, SITE_LINK1, SITE_LINK2, SITE_TIP, TH2, TWO_POINT,
)

STEPS = 8  # recorded steps of joint 2's turn


@njit(cache=True)
def actuate(s1, p, path, contacts, info, n):
    """Joint 2 turns inward from the rest pose until link 2 touches the object (touching link 1 at s1 [l]).

    Seen from joint 2 the object's centre is at distance D and angle delta;
    the turning link meets the circle first along its length when the tangent
    from joint 2 (angle delta - asin(r/D), foot sqrt(D^2 - r^2)) falls on it,
    else with its tip (|J + u(a) - C| = r, the law of cosines). Records the
    turn after the path's n rows; returns the recorded steps.
    """
    phi1 = p[P_PHI1]
    phi2 = p[P_PHI2]
    r = p[P_R]
    cx = p[P_XC]
    cy = p[P_YC0]
    jx = math.cos(phi1)
    jy = math.sin(phi1)
    dx = cx - jx
    dy = cy - jy
    d = math.hypot(dx, dy)
    delta = math.atan2(dy, dx)
    foot = math.sqrt(max(0.0, d * d - r * r))
    if foot <= 1.0:
        a = delta - math.asin(r / d)
        qx = jx + foot * math.cos(a)
        qy = jy + foot * math.sin(a)
        site = SITE_LINK2
    else:
        a = delta - math.acos((1.0 + d * d - r * r) / (2.0 * d))
        qx = jx + math.cos(a)
        qy = jy + math.sin(a)
        site = SITE_TIP
    a = phi1 + phi2 + wrap(a - phi1 - phi2)
    contact(contacts, 0, SITE_LINK1, s1 * jx, s1 * jy, cx, cy)
    contact(contacts, 1, site, qx, qy, cx, cy)
    sol = np.zeros(NSOL)
    sol[PX] = s1 * jx
    sol[PY] = s1 * jy
    for i in range(1, STEPS + 1):
        sol[TH2] = (a - phi1 - phi2) * i / STEPS
        n = record(path, n, 0.0, ACTUATE, sol)
    path[n - 1, PATH_STATE] = TWO_POINT
    info[I_ENDING] = END_TWO_POINT
    info[I_NCONTACTS] = 2
    info[I_MESSAGE] = MSG_ACTUATED
    return n
