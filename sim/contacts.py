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

import numpy as np

from .detect import TIP_TOL, classify_rows
from .model import Layout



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
