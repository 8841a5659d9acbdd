"""Contact classification from the engine's own contact sensors, vectorised over simulations.

Everything is in the grasper (base) frame of the simulated right finger, in
link lengths and radians. The contact sensors give, per finger geom touching
the object, the contact normal n (from the finger geom to the object), the
force in the contact frame and the signed distance. A capsule of radius eps
touching the object of radius r - eps is a line touching a circle of radius r,
so the contact point on the line model is ``C - r n`` (C the object's centre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from compliant_grasp.models import ContactState

from .model import Layout

# a link-2 contact is at the tip (the capsule's end cap) when its point on the line
# model lies within TIP_TOL [l] of the link's end. The sensors are one substep older
# than qpos, so a test on the normal's lean (n . u2 > 0) misreads a side contact of a
# fast-turning link (actuate) as a tip contact; positions lag by only ~1e-4 l.
TIP_TOL = 1e-3
# a contact slides when its friction uses this fraction of the cone, else it sticks (rolls)
SLIDE_FRACTION = 0.99

STATE_CODES = (ContactState.FREE, ContactState.TIP_STICK, ContactState.TIP_SLIDE, ContactState.LINK2_ROLL,
               ContactState.LINK2_SLIDE, ContactState.LINK1_ROLL, ContactState.LINK1_SLIDE, ContactState.ACTUATE,
               ContactState.TWO_POINT)


@dataclass
class Contacts:
    """One classification of n simulations; arrays of shape (n,) unless noted.

    touch1, touch2: link 1 / link 2 (or tip) touches the object: within the
        pair's margin (EngineOptions.touch_margin), which bridges the convex
        friction model's sub-margin lift-off of a sliding contact.
    pressed1, pressed2: that link is in actual contact (distance <= 0), carrying force.
    tip: the link-2 contact is at the tip.
    p1, p2: contact points on the line model, (n, 2) [l] (NaN where absent).
    beta1, beta2: contact angles around the centre from -y, towards the finger [rad].
    fn1, fn2: normal forces [k2/l]; ft1, ft2: friction on the finger along
        t = rot90(n_c), n_c the unit normal from the object's centre to the contact:
        along a link, its direction from base to tip (the analytic solver's sign) [k2/l].
    pen: deepest penetration of any finger contact [l] (>= 0).
    face: the object touches the face.
    a1, a2: absolute link angles [rad].
    """

    touch1: np.ndarray
    touch2: np.ndarray
    pressed1: np.ndarray
    pressed2: np.ndarray
    tip: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    beta1: np.ndarray
    beta2: np.ndarray
    fn1: np.ndarray
    fn2: np.ndarray
    ft1: np.ndarray
    ft2: np.ndarray
    pen: np.ndarray
    face: np.ndarray
    a1: np.ndarray
    a2: np.ndarray


def classify(sensordata: np.ndarray, qpos: np.ndarray, lay: Layout, phi1: np.ndarray, phi2: np.ndarray,
             centre: np.ndarray, r: np.ndarray, k2: np.ndarray) -> Contacts:
    """Classify n simulations' contacts.

    sensordata: (n, nsensordata); qpos: (n, nq).
    phi1, phi2, r, k2: per-simulation design and radius, (n,) [rad, rad, l, torque/rad].
    centre: the object's centre in the grasper frame, (n, 2) [l].
    """
    n = qpos.shape[0]
    flags = np.empty((5, n), dtype=np.bool_)
    vec = np.empty((2, n, 2))
    val = np.empty((9, n))
    centre = np.asarray(centre, dtype=float)
    classify_rows(np.arange(n), sensordata, qpos, lay.link1, lay.link2, lay.j1_q, lay.j2_q, phi1, phi2,
                  centre[:, 0].copy(), centre[:, 1].copy(), r, k2, TIP_TOL, flags, vec, val)
    touch1, touch2, tip, pressed1, pressed2 = flags
    face = sensordata[:, lay.face] > 0
    return Contacts(touch1=touch1, touch2=touch2, pressed1=pressed1, pressed2=pressed2, tip=tip, p1=vec[0],
                    p2=vec[1], beta1=val[0], beta2=val[1], fn1=val[2], fn2=val[3], ft1=val[4], ft2=val[5],
                    pen=val[6], face=face, a1=val[7], a2=val[8])


@numba.njit(cache=True)
def classify_rows(ids, sd, q, link1, link2, j1, j2, phi1, phi2, cx, cy, r, k2, tip_tol, flags, vec, val):
    """The per-row arithmetic of classify, compiled, for the simulations ids.

    Inputs are per simulation (row ids[j]); outputs per entry j: flags (touch1,
    touch2, tip, pressed1, pressed2), vec (p1, p2), val (beta1, beta2, fn1, fn2,
    ft1, ft2, pen, a1, a2). A contact sensor block is (found, force(3), dist,
    pos(3), normal(3), tangent(3)).
    """
    for j in range(ids.size):
        i = ids[j]
        a1 = phi1[i] + q[i, j1]
        a2 = a1 + phi2[i] + q[i, j2]
        val[7, j], val[8, j] = a1, a2
        ox, oy = cx[i], cy[i]
        deepest = 0.0
        for k in range(2):
            adr = link1 if k == 0 else link2
            touch = sd[i, adr] > 0
            flags[k, j] = touch
            if not touch:
                vec[k, j, 0] = vec[k, j, 1] = np.nan
                val[k, j] = np.nan
                val[2 + k, j] = val[4 + k, j] = 0.0
                flags[3 + k, j] = False
                continue
            f1, f2 = sd[i, adr + 2], sd[i, adr + 3]
            n0, n1, n2 = sd[i, adr + 8], sd[i, adr + 9], sd[i, adr + 10]
            s0, s1, s2 = sd[i, adr + 11], sd[i, adr + 12], sd[i, adr + 13]
            # second tangent = normal x first tangent; the sensor force acts on the
            # object (geom2), the finger feels its opposite
            u0, u1 = n1 * s2 - n2 * s1, n2 * s0 - n0 * s2
            fx, fy = -(f1 * s0 + f2 * u0), -(f1 * s1 + f2 * u1)
            px, py = ox - r[i] * n0, oy - r[i] * n1
            vec[k, j, 0], vec[k, j, 1] = px, py
            val[k, j] = np.arctan2(px - ox, -(py - oy))
            val[2 + k, j] = sd[i, adr + 1] / k2[i]
            # t = rot90 of the normal from the object's centre to the contact (-n): the analytic
            # solver's tangent; along a link it is the link's direction, base to tip
            val[4 + k, j] = (fx * n1 - fy * n0) / k2[i]
            dist = sd[i, adr + 4]
            flags[3 + k, j] = dist <= 0.0
            deepest = max(deepest, -dist)
        val[6, j] = deepest
        # the tip: link 2's contact within tip_tol of its end (joint 2 sits l = 1 along link 1)
        flags[2, j] = flags[1, j] and ((vec[1, j, 0] - np.cos(a1)) * np.cos(a2)
                                       + (vec[1, j, 1] - np.sin(a1)) * np.sin(a2) > 1.0 - tip_tol)
