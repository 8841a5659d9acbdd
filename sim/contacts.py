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

from compliant_grasp.models import ContactSite, ContactState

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
_CODE = {s: i for i, s in enumerate(STATE_CODES)}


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

    def state_codes(self, mu: np.ndarray, actuating: np.ndarray) -> np.ndarray:
        """The ContactState of each simulation, as indices into STATE_CODES (mu: (n,) friction)."""
        code = np.full(self.touch1.shape, _CODE[ContactState.FREE], dtype=np.int8)
        slide1 = np.abs(self.ft1) >= SLIDE_FRACTION * mu * self.fn1
        slide2 = np.abs(self.ft2) >= SLIDE_FRACTION * mu * self.fn2
        code[self.touch1] = np.where(slide1, _CODE[ContactState.LINK1_SLIDE], _CODE[ContactState.LINK1_ROLL])[self.touch1]
        on2 = self.touch2 & ~self.tip
        code[on2] = np.where(slide2, _CODE[ContactState.LINK2_SLIDE], _CODE[ContactState.LINK2_ROLL])[on2]
        at_tip = self.touch2 & self.tip
        code[at_tip] = np.where(slide2, _CODE[ContactState.TIP_SLIDE], _CODE[ContactState.TIP_STICK])[at_tip]
        code[self.touch1 & self.touch2] = _CODE[ContactState.TWO_POINT]
        code[actuating & ~(self.touch1 & self.touch2)] = _CODE[ContactState.ACTUATE]
        return code

    def site2(self) -> list[ContactSite]:
        return [ContactSite.TIP if t else ContactSite.LINK2 for t in self.tip]


def classify(sensordata: np.ndarray, qpos: np.ndarray, lay: Layout, phi1: np.ndarray, phi2: np.ndarray,
             centre: np.ndarray, r: np.ndarray, k2: np.ndarray) -> Contacts:
    """Classify n simulations' contacts.

    sensordata: (n, nsensordata); qpos: (n, nq).
    phi1, phi2, r, k2: per-simulation design and radius, (n,) [rad, rad, l, torque/rad].
    centre: the object's centre in the grasper frame, (n, 2) [l].
    """
    a1 = phi1 + qpos[:, lay.j1_q]
    a2 = a1 + phi2 + qpos[:, lay.j2_q]
    u1 = np.stack([np.cos(a1), np.sin(a1)], axis=1)
    u2 = np.stack([np.cos(a2), np.sin(a2)], axis=1)
    out = {}
    for k, adr in ((1, lay.link1), (2, lay.link2)):
        block = sensordata[:, adr:adr + 14]
        touch = block[:, 0] > 0
        n = block[:, 8:10]
        t1 = block[:, 11:14]
        t2 = np.cross(block[:, 8:11], t1)
        # the sensor force acts on the object (geom2); the finger feels its opposite
        f_tan = -(block[:, 2:3] * t1 + block[:, 3:4] * t2)[:, :2]
        p = centre - r[:, None] * n
        p[~touch] = np.nan
        out[f"touch{k}"] = touch
        out[f"p{k}"] = p
        out[f"beta{k}"] = np.where(touch, np.arctan2(p[:, 0] - centre[:, 0], -(p[:, 1] - centre[:, 1])), np.nan)
        out[f"fn{k}"] = np.where(touch, block[:, 1] / k2, 0.0)
        # t = rot90 of the normal from the object's centre to the contact (-n): the analytic
        # solver's tangent; along a link it is the link's direction, base to tip
        t = np.stack([n[:, 1], -n[:, 0]], axis=1)
        out[f"ft{k}"] = np.where(touch, np.einsum("ij,ij->i", f_tan, t) / k2, 0.0)
        out[f"dist{k}"] = np.where(touch, block[:, 4], 0.0)
        if k == 2:
            knee = u1  # joint 2 sits one link length (l = 1) along link 1
            out["tip"] = touch & (np.einsum("ij,ij->i", p - knee, u2) > 1.0 - TIP_TOL)
    dist1, dist2 = out.pop("dist1"), out.pop("dist2")
    pressed1, pressed2 = out["touch1"] & (dist1 <= 0.0), out["touch2"] & (dist2 <= 0.0)
    pen = np.maximum(0.0, -np.minimum(dist1, dist2))
    face = sensordata[:, lay.face] > 0
    return Contacts(pressed1=pressed1, pressed2=pressed2, pen=pen, face=face, a1=a1, a2=a2, **out)
