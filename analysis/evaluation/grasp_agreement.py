"""The engine's grasp test judged by theory on the engine's own closed contacts.

:func:`verdict_agreement` sets the engine's rigid verdict of each
:class:`models.GraspResult` against the closure LP of :mod:`models.grasp_theory`
on the contacts the engine closed (all of them, the robot face included), and
gives every disagreement one cause from :data:`CAUSES`; it also compares the
per-direction holds with theory's per-direction answers. Results with status
ERROR are counted apart and never judged. The critical-friction test and the
strength correlation are in :mod:`.grasp_friction`, the readings and the
mirror in :mod:`.grasp_readings`.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from compliant_grasp.models import FACE, ClosedContact, Finger, GraspResult, Status, mirror_x, right_finger_points
from compliant_grasp.models.grasp_theory import GraspTheory, directions_resisted, grasp_theory, rigid_verdict

# why theory and engine disagree on one grasp: the first cause that applies, in this order
CAUSES = {
    "contact_extra": "dropping the contacts that carry no normal force makes theory agree",
    "contact_missing": "adding a contact where a finger link or the face lies within hold_distance of the "
                       "object, not touching it, makes theory agree",
    "near_degenerate": "the contact set is within the stated margin of a closure boundary (largest normal gap "
                       "near 180 deg, or mu near mu*)",
    "preload": "theory is force-closed, the engine let go, and only in directions that theory resists by "
               "friction alone: force closure presumes a squeeze, and welded fingers squeeze only with the "
               "grip's preload kept in the hold with friction (GraspOptions.force_preload)",
    "threshold": "a direction on which engine and theory differ moved within a factor of the hold distance",
    "unexplained": "none of the above",
}
NEAR_GAP_DEG = 2.0  # a normal gap within this of 180 deg is near the form-closure boundary [deg]
NEAR_MU = 0.2  # mu within this share of mu* is near the force-closure boundary [-]
NEAR_DISTANCE = 2.0  # a displacement within this factor of hold_distance is near the hold threshold [-]


def label(g: GraspResult) -> str:
    """A grasp in words: design, object, finger under test and how its push ended."""
    d = g.design
    return (f"{d.phi1_deg:g}/{d.phi2_deg:g} k1/k2 {d.k_ratio:g} r {g.obj.r:g} xc {g.obj.xc:g} "
            f"{g.finger.value} {g.push_ending.value}")


def judged(results: Sequence[GraspResult]) -> list[int]:
    """Indices of the results with a closed state and a hold (status OK)."""
    return [i for i, g in enumerate(results) if g.status is Status.OK and g.closed is not None and g.hold is not None]


def theory_of(g: GraspResult, mu: float | None = None, contacts=None) -> GraspTheory:
    """Theory on a grasp's closed contacts (all of them, the face included) at mu (default: the scenario's)."""
    cl = g.closed
    contacts = cl.contacts if contacts is None else contacts
    points = np.array([c.point for c in contacts], dtype=float).reshape(-1, 2)
    normals = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 2)
    return grasp_theory(points, normals, cl.centre, cl.r, g.scenario.mu if mu is None else mu)


def theories(results: Sequence[GraspResult]) -> list[GraspTheory | None]:
    """theory_of every judged result (None for the others), to share between the functions below."""
    ok = set(judged(results))
    return [theory_of(g) if i in ok else None for i, g in enumerate(results)]


def _verdict(g: GraspResult, contacts) -> str:
    cl = g.closed
    points = np.array([c.point for c in contacts], dtype=float).reshape(-1, 2)
    normals = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 2)
    if len(contacts) == 0:
        return "none"
    return rigid_verdict(points, normals, cl.centre, cl.r, g.scenario.mu).value


def _segment_gap(a, b, centre, r):
    """(gap [l], closest point) of the segment a-b to the disc."""
    ab = b - a
    s = float(np.clip(np.dot(centre - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0))
    q = a + s * ab
    return float(np.linalg.norm(q - centre)) - r, q


def near_links(g: GraspResult, distance: float):
    """Links and the face within ``distance`` [l] of the object that carry no recorded contact.

    Returns (finger or None, site, point on the circle, inward normal) per near
    link: the contact it would make if the object moved towards it.
    """
    cl = g.closed
    c = np.asarray(cl.centre, dtype=float)
    touched = {(x.finger, "link2" if x.site == "tip" else x.site) for x in cl.contacts}
    out = []
    for f in cl.fingers:
        joint2, tip = right_finger_points(g.design, f.theta1, f.theta2)
        if f.finger is Finger.LEFT:
            joint2, tip = mirror_x(joint2), mirror_x(tip)
        for site, (a, b) in (("link1", (np.zeros(2), joint2)), ("link2", (joint2, tip))):
            gap, q = _segment_gap(np.asarray(a, float), np.asarray(b, float), c, cl.r)
            if (f.finger, site) not in touched and gap < distance:
                u = (q - c) / np.linalg.norm(q - c)
                out.append(ClosedContact(f.finger, site, tuple(c + cl.r * u), tuple(-u), 0.0))
    if (None, FACE) not in touched and c[1] - cl.r < distance:
        out.append(ClosedContact(None, FACE, (float(c[0]), float(c[1] - cl.r)), (0.0, 1.0), 0.0))
    return out


def _per_direction(g: GraspResult):
    """Per direction, (theory held at mu = 0, at mu) against the engine's (held_form, held_force)."""
    cl, h = g.closed, g.hold
    points, normals = cl.points(), cl.normals()
    if len(points) == 0:
        none = np.zeros(len(h.angles), dtype=bool)
        return none, none
    form = directions_resisted(points, normals, cl.centre, cl.r, 0.0, h.angles)
    force = directions_resisted(points, normals, cl.centre, cl.r, g.scenario.mu, h.angles)
    return form, force


def _near_boundary(t: GraspTheory, mu: float, near_gap_deg: float, near_mu: float) -> bool:
    gap = abs(math.degrees(t.form_gap_rad) - 180.0) < near_gap_deg
    star = t.critical_mu
    return gap or (0.0 < star < math.inf and abs(mu / star - 1.0) < near_mu)


def _threshold(g: GraspResult, form, force, near_distance: float) -> bool:
    h, d = g.hold, g.options.hold_distance
    for theory, held, disp in ((form, h.held_form, h.displacement_form), (force, h.held_force, h.displacement_force)):
        for t, e, x in zip(theory, held, disp):
            if bool(t) != bool(e) and d / near_distance <= x <= d * near_distance:
                return True
    return False


def disagreement_cause(g: GraspResult, t: GraspTheory, near_gap_deg: float = NEAR_GAP_DEG,
                       near_mu: float = NEAR_MU, near_distance: float = NEAR_DISTANCE) -> str:
    """The first cause of :data:`CAUSES` that explains why theory's verdict differs from the engine's."""
    engine = g.hold.verdict.value
    contacts = g.closed.contacts
    carrying = tuple(c for c in contacts if c.force > 0.0)
    if len(carrying) < len(contacts) and _verdict(g, carrying) == engine:
        return "contact_extra"
    near = near_links(g, g.options.hold_distance)
    if near and _verdict(g, contacts + tuple(near)) == engine:
        return "contact_missing"
    if _near_boundary(t, g.scenario.mu, near_gap_deg, near_mu):
        return "near_degenerate"
    form, force = _per_direction(g)
    if engine == "none" and t.verdict.value == "force":
        let_go = ~np.asarray(g.hold.held_force, dtype=bool)
        if np.all(force[let_go] & ~form[let_go]):
            return "preload"
    if _threshold(g, form, force, near_distance):
        return "threshold"
    return "unexplained"


@dataclass(frozen=True)
class VerdictRow:
    """One judged grasp: engine and theory verdicts, and why they differ.

    theory: rigid_verdict (force closure in (fx, fy, tz / r)). directions_agree: share of the
    2 x directions per-direction holds (mu = 0 and mu) on which engine and theory agree.
    cause: '' when engine == theory, else a key of CAUSES.
    """

    index: int
    label: str
    engine: str
    theory: str
    directions_agree: float
    cause: str


@dataclass(frozen=True)
class VerdictAgreement:
    """The engine's rigid verdicts against theory (:func:`verdict_agreement`).

    judged: grasps with a closed state; errors: grasps the engine failed on.
    agree: grasps whose engine verdict equals theory's. confusion[engine][theory]: counts.
    causes: disagreements per cause (every key of CAUSES, zeros kept).
    """

    rows: tuple[VerdictRow, ...]
    judged: int
    errors: int
    agree: int
    confusion: dict = field(default_factory=dict)
    causes: dict = field(default_factory=dict)

    @property
    def share(self) -> float:
        return self.agree / self.judged if self.judged else math.nan

    def disagreements(self) -> list[VerdictRow]:
        return [r for r in self.rows if r.cause]

    def lines(self) -> list[str]:
        """The table in words."""
        out = [f"rigid verdict, engine = theory: {self.agree} of {self.judged} ({100 * self.share:.1f} %), "
               f"{self.errors} engine errors"]
        out += [f"  {cause}: {n}  ({CAUSES[cause]})" for cause, n in self.causes.items() if n]
        out += [f"  {r.label}: engine {r.engine}, theory {r.theory} ({r.cause})" for r in self.disagreements()]
        return out

    def to_json(self) -> dict:
        return {"judged": self.judged, "errors": self.errors, "agree": self.agree,
                "confusion": self.confusion, "causes": self.causes,
                "disagreements": [r.__dict__ for r in self.disagreements()]}


def verdict_agreement(results: Sequence[GraspResult], theory: Sequence[GraspTheory | None] | None = None,
                      near_gap_deg: float = NEAR_GAP_DEG, near_mu: float = NEAR_MU,
                      near_distance: float = NEAR_DISTANCE) -> VerdictAgreement:
    """The engine's rigid verdicts against the LP on the engine's own closed contacts, disagreements classed."""
    theory = theories(results) if theory is None else theory
    rows = []
    for i in judged(results):
        g, t = results[i], theory[i]
        engine = g.hold.verdict.value
        form, force = _per_direction(g)
        agree_dirs = np.concatenate([form == np.asarray(g.hold.held_form), force == np.asarray(g.hold.held_force)])
        cause = "" if t.verdict.value == engine else disagreement_cause(g, t, near_gap_deg, near_mu, near_distance)
        rows.append(VerdictRow(i, label(g), engine, t.verdict.value, float(np.mean(agree_dirs)), cause))
    confusion: dict = {}
    for r in rows:
        confusion.setdefault(r.engine, Counter())[r.theory] += 1
    causes = Counter(r.cause for r in rows if r.cause)
    return VerdictAgreement(tuple(rows), len(rows), len(results) - len(rows), sum(not r.cause for r in rows),
                            {e: dict(c) for e, c in sorted(confusion.items())}, {c: causes[c] for c in CAUSES})
