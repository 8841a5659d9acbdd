"""The object pressed into the robot face through a contact at the base joint (problem.md section 4).

An object pressed towards the face on link 1 near the base joint deflects
joint 1 through a lever that shrinks as the push advances: friction along
link 1 has no moment about the base joint, so the torque balance there is
``fn s = k1 |th1|`` (fn the contact's normal force [k2/l], s its distance from
the base joint [l]) and the force needed to advance grows like ``1 / s`` while
|th1| grows and s falls. Where the contact runs into the base joint (s -> 0 as
the object reaches the face) that force grows without bound: a backend with a
bounded drive force stops just short of the face. problem.md section 4 makes this
``deflection_limit`` in both backends, not ``jammed``.

The rule reads only what a backend sees at the end of the push: which links
touch, the contact's lever now and at an earlier point of the push, and the
object's distance from the face. It states the force's growth through its
cause (the lever shrinking with travel) rather than through force samples,
because an engine's sliding contact force chatters (it lifts off and lands
within its touch band), so one or two force samples are no trend.
"""

from __future__ import annotations

import math

# The contact lies within this distance of the base joint [l]: the inner quarter of link 1,
# where the torque balance fn = k1 |th1| / s needs at least four times the force that the same
# deflection needs at the knee (s = l), and where, as s falls further, the force grows
# fastest (d fn / d s = -fn / s). A contact farther out holds joint 1 through a lever of the
# order of the link, and the force it needs stays bounded all the way to the face.
BASE_LEVER_MAX = 0.25
# The object's lowest point lies within this distance of the face [l] (yc - r): a fifth of a
# link, so that the push was pressing the object towards the face rather than somewhere in
# the middle of the finger's range. For an object centred on the centreline the gap at a
# lever s is r (sqrt(1 + (s / r)^2) - 1), which for s <= BASE_LEVER_MAX and the grid's radii
# (r >= 0.1 l) stays below 0.17 l.
FACE_GAP_MAX = 0.2


def lever_of(x: float, y: float) -> float:
    """A contact point's distance from the base joint at the origin [l]."""
    return math.hypot(x, y)


def pressed_into_face(link1_only: bool, lever: float, lever_before: float, face_gap: float) -> bool:
    """The object is pressed into the face through a contact running into the base joint.

    link1_only: link 1 touches the object and link 2 (and the tip) does not.
    lever: the link-1 contact's distance from the base joint at the end [l].
    lever_before: the same at an earlier point of the push [l] (NaN if unknown: not this event).
    face_gap: the object's distance from the face, yc - r [l].

    True when the contact is within BASE_LEVER_MAX of the base joint, has moved
    towards it since the earlier point (so the force needed, k1 |th1| / s,
    grew with travel), and the object is within FACE_GAP_MAX of the face.
    """
    if not link1_only or not (math.isfinite(lever) and math.isfinite(lever_before) and math.isfinite(face_gap)):
        return False
    return lever <= BASE_LEVER_MAX and lever < lever_before and face_gap <= FACE_GAP_MAX
