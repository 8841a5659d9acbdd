"""First contact of the approaching object with the rest-pose finger (problem.md section 2, item 1).

The object's centre moves down the line x = xc (in the grasper frame); it
first touches the rest finger where the centre meets the top of the finger's
Minkowski sum with a disc of radius r: the links offset by r along their upper
normals, and discs of radius r around the base, the knee and the tip.
"""

from __future__ import annotations

import math

from .outcomes import ContactSite
from .params import FingerDesign


def first_contact(design: FingerDesign, r: float, xc: float) -> tuple[float, ContactSite]:
    """Centre height yc [l] and site of the right rest finger's first contact.

    xc: the centre's x in the right finger's frame [l] (the left finger at xc
        is the right finger at -xc).
    Returns (yc, site), or (nan, NONE) when the line x = xc misses the finger
    or the first contact would lie at or below the face (yc <= r: the object
    reaches the face first, problem.md section 4 no_contact).
    """
    ll = design.link_length
    a1, a2 = design.phi1, design.phi1 + design.phi2
    base = (0.0, 0.0)
    knee = (ll * math.cos(a1), ll * math.sin(a1))
    tip = (knee[0] + ll * math.cos(a2), knee[1] + ll * math.sin(a2))
    best = (-math.inf, ContactSite.NONE)
    # links first so that a tie with an end disc (the straight finger) is a link contact; the knee is
    # link 1's far end, as in the analytic kernel's own first contact (tests/test_approach.py compares them)
    for start, angle, site in ((base, a1, ContactSite.LINK1), (knee, a2, ContactSite.LINK2)):
        c, s = math.cos(angle), math.sin(angle)
        if c > 1e-12:
            along = (xc - start[0] + r * s) / c
            if -1e-12 <= along <= ll + 1e-12:
                best = max(best, (start[1] + along * s + r * c, site), key=lambda t: t[0])
    for point, site in ((base, ContactSite.LINK1), (knee, ContactSite.LINK1), (tip, ContactSite.TIP)):
        dx = xc - point[0]
        if abs(dx) <= r:
            yc = point[1] + math.sqrt(r * r - dx * dx)
            if yc > best[0] + 1e-12:
                best = (yc, site)
    if best[1] is ContactSite.NONE or best[0] <= r + 1e-12:
        return math.nan, ContactSite.NONE
    return best
