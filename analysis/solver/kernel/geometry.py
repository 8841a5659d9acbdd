"""The finger's geometry: angles, the two-link inverse kinematics, closest points, and first touch.

Frame: the right finger's grasper frame, base at the origin, links of unit
length; link 1 from the base to joint 2 (the knee), link 2 from the knee to
the tip. Segment 1 is link 1, segment 2 is link 2.
"""

from __future__ import annotations

import math

from numba import njit

from .tables import (
    A1, A2, LINK1_SLIDE, P_CY, P_PHI1, P_PHI2, P_R, P_XC, P_YC0, SITE_BASE, SITE_LINK1, SITE_LINK2, SITE_NONE,
    SITE_TIP,
)

END_TIE = 1e-12  # [l]: at first contact an end point must be this much higher than a link's touch to win


@njit(cache=True)
def wrap(a):
    """An angle in [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def tip_ik(tx, ty, branch):
    """Two-link inverse kinematics (unit links) of tip (tx, ty): ok, a1, a2; branch +1 bends the knee outward."""
    cg = 0.5 * (tx * tx + ty * ty) - 1.0
    if cg > 1.0 or cg < -1.0:
        return False, 0.0, 0.0
    gam = branch * math.acos(cg)
    a1 = math.atan2(ty, tx) - 0.5 * gam
    return True, a1, a1 + gam


@njit(cache=True)
def seg_closest(ax, ay, bx, by, cx, cy):
    """Distance from (cx, cy) to segment a-b, the parameter t in [0, 1] and the closest point."""
    ex = bx - ax
    ey = by - ay
    t = ((cx - ax) * ex + (cy - ay) * ey) / (ex * ex + ey * ey)
    t = min(1.0, max(0.0, t))
    qx = ax + t * ex
    qy = ay + t * ey
    return math.hypot(cx - qx, cy - qy), t, qx, qy


@njit(cache=True)
def second_gap(kind, sol, y, p):
    """Distance from the object to the link not in contact, minus r [l] (negative: a second contact)."""
    cx = p[P_XC]
    cy = p[P_YC0] - y
    jx = math.cos(sol[A1])
    jy = math.sin(sol[A1])
    if kind == LINK1_SLIDE:
        d, _, _, _ = seg_closest(jx, jy, jx + math.cos(sol[A2]), jy + math.sin(sol[A2]), cx, cy)
    else:
        d, _, _, _ = seg_closest(0.0, 0.0, jx, jy, cx, cy)
    return d - p[P_R]


@njit(cache=True)
def segment(seg, th1, th2, p):
    """Segment seg's end points (ax, ay, bx, by) and joint 2 (jx, jy) [l] at deflections (th1, th2) [rad]."""
    a1 = p[P_PHI1] + th1
    a2 = a1 + p[P_PHI2] + th2
    jx = math.cos(a1)
    jy = math.sin(a1)
    if seg == 1:
        return 0.0, 0.0, jx, jy, jx, jy
    return jx, jy, jx + math.cos(a2), jy + math.sin(a2), jx, jy


@njit(cache=True)
def gap(seg, th1, th2, p):
    """Distance from the object's centre (xc, cy) to segment seg, minus r [l], and the closest point's t."""
    cx = p[P_XC]
    cy = p[P_CY]
    ax, ay, bx, by, _, _ = segment(seg, th1, th2, p)
    ex = bx - ax
    ey = by - ay
    t = ((cx - ax) * ex + (cy - ay) * ey) / (ex * ex + ey * ey)
    t = min(1.0, max(0.0, t))
    return math.hypot(cx - ax - t * ex, cy - ay - t * ey) - p[P_R], t


@njit(cache=True)
def first_touch(p, below, end_tie):
    """Where the circle descending along x = xc, its centre below height `below`, first meets the rest finger.

    Returns (site, yc, param): the site, the centre height [l] and the
    parameter (s along the link, or the tip's contact angle b). Each segment
    is touched first at its upper tangent point (when the foot lies on the
    segment) or at an end point (the tip, the knee as link 1's far end, the
    base: SITE_BASE); the highest touch wins, an end point only where it is
    higher than the best so far by end_tie [l]. SITE_NONE where nothing lies below.
    """
    phi1 = p[P_PHI1]
    r = p[P_R]
    xc = p[P_XC]
    a2 = phi1 + p[P_PHI2]
    jx = math.cos(phi1)
    jy = math.sin(phi1)
    tx = jx + math.cos(a2)
    ty = jy + math.sin(a2)
    best = -math.inf
    site = SITE_NONE
    param = 0.0
    for seg in (1, 2):
        ax = 0.0 if seg == 1 else jx
        ay = 0.0 if seg == 1 else jy
        ang = phi1 if seg == 1 else a2
        c = math.cos(ang)
        if c > 1e-12:
            s = (xc - ax + r * math.sin(ang)) / c
            if 0.0 <= s <= 1.0:
                yc = ay + s * math.sin(ang) + r * c
                if best < yc < below:
                    best = yc
                    site = SITE_LINK1 if seg == 1 else SITE_LINK2
                    param = s
    for ex, ey, es, ep, tie in ((tx, ty, SITE_TIP, 0.0, 0.0), (jx, jy, SITE_LINK1, 1.0, end_tie),
                                (0.0, 0.0, SITE_BASE, 0.0, end_tie)):
        if abs(xc - ex) <= r:
            yc = ey + math.sqrt(r * r - (xc - ex) ** 2)
            if best + tie < yc < below:
                best = yc
                site = es
                param = math.asin((tx - xc) / r) if es == SITE_TIP else ep
    return site, best, param


@njit(cache=True)
def first_contact(p):
    """The approach: where the object, descending along x = xc from above, first touches the rest finger.

    Returns (site, yc0, param) as :func:`first_touch` does; ties between a
    link and an end point go to the link, and a first touch at the base is no
    contact (SITE_NONE: the object reaches the robot face first).
    """
    site, yc, param = first_touch(p, math.inf, END_TIE)
    return (SITE_NONE if site == SITE_BASE else site), yc, param


@njit(cache=True)
def next_touch(p, yc_now):
    """Where the object, descending along x = xc from centre height yc_now [l], touches the rest finger next.

    Returns (site, yc, param) as :func:`first_touch` does, of the touches
    below yc_now - 1e-12; a touch at the base is link 1's (param 0), which
    lies on the robot face.
    """
    site, yc, param = first_touch(p, yc_now - 1e-12, 0.0)
    return (SITE_LINK1 if site == SITE_BASE else site), yc, param
