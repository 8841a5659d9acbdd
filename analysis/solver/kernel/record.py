"""What a push records: its path (one row a step, the columns PATH_*) and its final contacts (C_*).

A path row holds the travel, the deflections, the state and the contact point
and force of one step (:data:`.tables.PATH_Y` ...); a jump records its
configurations before and after as two rows at the same travel. A contact row
holds the site, the point and the contact angle beta around the object
(``atan2(px - xc, -(py - yc))``).
"""

from __future__ import annotations

import math

from numba import njit

from .geometry import seg_closest
from .states import site_of_state
from .tables import (
    A1, A2, C_BETA, C_SITE, C_X, C_Y, FN, FT, I_NCONTACTS, LINK1_SLIDE, P_XC, P_YC0, PATH_FN, PATH_FT, PATH_PX,
    PATH_PY, PATH_STATE, PATH_TH1, PATH_TH2, PATH_Y, PX, PY, SITE_LINK1, SITE_LINK2, SITE_TIP, TH1, TH2,
)


@njit(cache=True)
def record(path, n, y, kind, sol):
    """Write row n of the path: the solution sol of state kind at travel y; the next row's index."""
    path[n, PATH_Y] = y
    path[n, PATH_TH1] = sol[TH1]
    path[n, PATH_TH2] = sol[TH2]
    path[n, PATH_STATE] = kind
    path[n, PATH_PX] = sol[PX]
    path[n, PATH_PY] = sol[PY]
    path[n, PATH_FN] = sol[FN]
    path[n, PATH_FT] = sol[FT]
    return n + 1


@njit(cache=True)
def contact(contacts, i, site, px, py, cx, cy):
    """Write contact row i: site, the point (px, py) and its angle around the centre (cx, cy)."""
    contacts[i, C_SITE] = site
    contacts[i, C_X] = px
    contacts[i, C_Y] = py
    contacts[i, C_BETA] = math.atan2(px - cx, -(py - cy))


@njit(cache=True)
def two_point(kind, sol, y, p, contacts, info):
    """The two contacts of a two-point contact: the one in progress (state kind), then the other link's."""
    cx = p[P_XC]
    cy = p[P_YC0] - y
    jx = math.cos(sol[A1])
    jy = math.sin(sol[A1])
    contact(contacts, 0, site_of_state(kind), sol[PX], sol[PY], cx, cy)
    if kind == LINK1_SLIDE:
        _, t, qx, qy = seg_closest(jx, jy, jx + math.cos(sol[A2]), jy + math.sin(sol[A2]), cx, cy)
        site = SITE_TIP if t >= 1.0 - 1e-9 else SITE_LINK2
    else:
        _, t, qx, qy = seg_closest(0.0, 0.0, jx, jy, cx, cy)
        site = SITE_LINK1
    contact(contacts, 1, site, qx, qy, cx, cy)
    info[I_NCONTACTS] = 2
