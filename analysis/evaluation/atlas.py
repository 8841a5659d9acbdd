"""The disagreement atlas's classes: every matched trial whose two backends' outcomes differ, placed in a class.

A class is one off-diagonal cell of the outcome confusion matrix (analytic
outcome, engine outcome; both directions are separate cells) within one
stratum of :mod:`.strata` (``quasi_static``, ``snap``, ``degenerate``). Each
trial of a class is then given the mechanism that explains its disagreement
(:data:`MECHANISMS`), by the first rule of :func:`mechanism_of` that holds; a
class can hold trials of several mechanisms, and the atlas lists each
(class, mechanism) pair as one entry with its count and designs.

The mechanisms and the rules are those of problem.md (sections 2.4, 2.5, 7)
and docs/engine.md; which engine parameter controls each, and the experiment
that changes it, are :mod:`compliant_grasp.analysis.studies.atlas`'s.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from compliant_grasp.models import ClosureReading, FingersOption, Outcome

from .strata import trial_stratum
from .workspace import Scans

# the analytic solver's messages (analysis/solver/trials.py MESSAGES) that name a mechanism
KNEE_SINGULARITY_TEXT = "the contact runs into the knee"
KNEE_STRAIGHT_TEXT = "the finger rests where its knee is straight"
TIP_PASSED_TEXT = "the object passed the tip on the outside"
RACE_TRAVEL = 0.02  # [l]: two-point contact and the deflection limit this close in travel are a race
SMALL_OBJECT_R = 0.1  # [l]: eps / r = 0.1 at the default eps, where the capsule's end cap rolls (issue evidence 3)

MECHANISMS = {
    "engine_error": "the engine ends the push as an error; on the straight fingers (phi2 = 0) a penetration "
                    "beyond penetration_tol at the first contact: the soft contact (solref) lets the object sink "
                    "deeper than the tolerance before the straight finger, whose springs have little moment arm "
                    "against a push along it, gives way",
    "drive_saturation_face": "the analytic push reaches the deflection limit (the finger or the object at the "
                             "robot face), while the engine's base drive, bounded at jam_force, saturates first: "
                             "pressing the object onto the finger near the face needs a base force that grows "
                             "without bound there (on a straight finger, also where its knee bends inward)",
    "knee_singularity": "the analytic contact runs into the knee, where f_n = k2 th2 / s2 grows without bound "
                        "(a force on link 2's line has no moment about joint 2 as s2 goes to 0); the engine's "
                        "contact acts on a capsule's surface, eps from the link's line, so its friction keeps a "
                        "moment arm eps about joint 2 and the force needed stays bounded: the thinner the links "
                        "(eps), the more the engine jams where the analytic push does",
    "phi1_edge": "phi1 = 0: link 1 lies on the face, the finger starts at the deflection limit, and a tiny "
                 "perturbation of phi1 changes the outcome (problem.md section 2.5)",
    "knee_bifurcation": "phi2 = 0: the straight finger's knee is a bifurcation; the analytic solver takes the "
                        "outward branch, the engine's knee bends inward by a fraction of a degree "
                        "(problem.md section 2.5)",
    "knee_straight_rest": "the analytic finger rests with its knee straight, where the contact states' outward "
                          "knee branch ends; the engine's knee passes straight and bends on",
    "snap_landing": "a snap decides the push: the analytic tip reaches the edge of its friction cone, loses "
                    "equilibrium and jumps; the engine's tip, whose friction MuJoCo's noslip post-solver and "
                    "elliptic cone resolve, does not slip there, and its finger follows another branch",
    "tip_pass": "the analytic object passes the point tip on the outside and is released; the engine's tip is "
                "a capsule end cap of radius eps, round which the object rolls on towards the face",
    "two_point_face_race": "two-point contact and the deflection limit arrive within 0.02 l of travel of each other: "
                           "a race that the engine's push speed (how closely it follows the quasi-static limit) and "
                           "its soft contact (solref) can tip",
    "capsule_cap": "a small object (r/l 0.1): the engine's sticking tip is a capsule cap of radius eps that "
                   "rolls round the object by (eps / r) x the change of link 2's angle, which the point tip "
                   "of the line model does not",
    "engine_dynamics": "no named rule holds: the engine's push at a finite speed (0.1 l/s, its finger's inertia "
                       "and damping) against the analytic quasi-static limit, and its soft contact",
}


@dataclass(frozen=True)
class Member:
    """One disagreeing matched trial: its design cell (phi1, phi2, k1/k2, r), xc [l], stratum, both backends'
    stored trials and outcomes (None: an engine error), and the deciding fingers' messages."""

    cell: tuple
    xc: float
    stratum: str
    analytic: object  # StoredTrial
    engine: object  # StoredTrial
    analytic_outcome: Outcome | None
    engine_outcome: Outcome | None
    analytic_message: str
    engine_message: str

    @property
    def labels(self) -> tuple[str, str]:
        return _label(self.analytic_outcome), _label(self.engine_outcome)


@dataclass(frozen=True)
class Entry:
    """One (class, mechanism) pair of the atlas: stratum, analytic and engine outcome labels, the mechanism,
    its members in (cell, xc) order."""

    stratum: str
    analytic: str
    engine: str
    mechanism: str
    members: tuple[Member, ...]

    @property
    def name(self) -> str:
        return f"{self.stratum}: analytic {self.analytic} / engine {self.engine} [{self.mechanism}]"

    @property
    def count(self) -> int:
        return len(self.members)

    @property
    def designs(self) -> list[tuple]:
        return sorted({m.cell for m in self.members})

    @property
    def degenerate(self) -> bool:
        return self.stratum == "degenerate"


def _label(outcome: Outcome | None) -> str:
    return "error" if outcome is None else outcome.value


def mechanism_of(m: Member) -> str:
    """The mechanism of one disagreeing trial: the first rule that holds, in the order of :data:`MECHANISMS`."""
    p1, p2, _, r = m.cell
    a, e = m.analytic_outcome, m.engine_outcome
    if e is None:
        return "engine_error"
    if a is Outcome.DEFLECTION_LIMIT and e is Outcome.JAMMED:
        return "drive_saturation_face"
    if a is Outcome.JAMMED and KNEE_SINGULARITY_TEXT in m.analytic_message:
        return "knee_singularity"
    if p1 == 0.0:
        return "phi1_edge"
    if p2 == 0.0:
        return "knee_bifurcation"
    if a is Outcome.JAMMED and KNEE_STRAIGHT_TEXT in m.analytic_message:
        return "knee_straight_rest"
    if m.stratum == "snap":
        return "snap_landing"
    if a is Outcome.RELEASED and TIP_PASSED_TEXT in m.analytic_message:
        return "tip_pass"
    if {a, e} == {Outcome.SUCCESS, Outcome.DEFLECTION_LIMIT} and _travel_gap(m) < RACE_TRAVEL:
        return "two_point_face_race"
    if r <= SMALL_OBJECT_R + 1e-9:
        return "capsule_cap"
    return "engine_dynamics"


def _travel_gap(m: Member) -> float:
    """|analytic - engine| travel at the end of the deciding fingers' pushes [l] (the right finger's where the
    left never touched)."""
    fa = m.analytic.right if m.analytic.left.ending.value == "no_contact" else m.analytic.left
    fb = m.engine.right if m.engine.left.ending.value == "no_contact" else m.engine.left
    return abs(fa.travel - fb.travel)


def _deciding(scans: Scans, t, reading, fingers):
    outcome, finger = scans.outcome(t, reading, fingers)
    return outcome, (t.right if finger.value == "right" else t.left)


def disagreements(a: Scans, b: Scans, reading: ClosureReading = ClosureReading(None),
                  fingers: FingersOption = FingersOption.INDEPENDENT) -> list[Member]:
    """Every matched trial whose outcomes differ (a: the analytic scans, b: the engine's), in (cell, xc) order."""
    out = []
    for cell, xc, ta, tb in a.matched(b, ordered=True):
        oa, fa = _deciding(a, ta, reading, fingers)
        ob, fb = _deciding(b, tb, reading, fingers)
        if oa == ob:
            continue
        stratum = trial_stratum(cell, bool(fa.snaps) or bool(fb.snaps))
        engine_message = tb.trial().message if ob is None else fb.message
        out.append(Member(cell, xc, stratum, ta, tb, oa, ob, fa.message, engine_message))
    return out


def entries(members: list[Member]) -> list[Entry]:
    """The atlas's entries: members grouped by (stratum, analytic, engine, mechanism), largest first (ties by
    name)."""
    groups: dict[tuple, list[Member]] = defaultdict(list)
    for m in members:
        groups[(m.stratum, *m.labels, mechanism_of(m))].append(m)
    out = [Entry(*key, tuple(ms)) for key, ms in groups.items()]
    return sorted(out, key=lambda e: (-e.count, e.name))


def sample(members: tuple[Member, ...], size: int) -> tuple[Member, ...]:
    """A deterministic sample of at most size members: evenly spaced over the (cell, xc) order, first included."""
    n = len(members)
    if n <= size:
        return members
    return tuple(members[(i * n) // size] for i in range(size))


def agreeing_trials(a: Scans, b: Scans, cells: set, reading: ClosureReading = ClosureReading(None),
                    fingers: FingersOption = FingersOption.INDEPENDENT) -> list[tuple]:
    """(cell, xc, analytic trial, engine trial) of the matched trials of these cells whose outcomes agree, in
    (cell, xc) order: the control trials an engine change must not move."""
    out = []
    for cell in sorted(cells):
        mine, theirs = a.cells.get(cell, {}), b.cells.get(cell, {})
        for xc in sorted(mine, reverse=True):
            ta, tb = mine[xc], theirs.get(xc)
            if tb is not None and a.outcome(ta, reading, fingers)[0] == b.outcome(tb, reading, fingers)[0]:
                out.append((cell, xc, ta, tb))
    return out
