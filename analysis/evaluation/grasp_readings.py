"""The closure readings judged by the engine's grasp test, and the mirror the paper assumed, measured.

- :func:`reading_predictions`: each closure reading of problem.md section 3.2
  applied to the capture contacts of the push under test is a prediction
  (success exactly when the push ended two-point and the reading passes);
  the truths are the engine's rigid verdict ``form``, held with friction
  (``force`` or ``form``) and the compliant strength at or above each level
  of :data:`STRENGTH_LEVELS`. Per reading and truth: accuracy, false
  successes, false failures.
- :func:`mirror_statistics`: how often the real other finger's closed
  contacts match the mirror image of the tested finger's capture contacts
  (the paper's "if the other finger were actuated ... due to symmetry").
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import (
    EQUATOR, FORCE, TWO_POINT, ClosureReading, Ending, Finger, GraspResult, closure_holds, contact_beta, mirror_x,
)

from .grasp_agreement import judged

GRASP_READINGS = (TWO_POINT, EQUATOR, *(ClosureReading(float(b)) for b in range(5, 90, 5)), FORCE)
STRENGTH_LEVELS = (0.5, 1.0, 2.0)  # compliant strength levels [grip_torque / l]
BETA_TOL_DEG = 5.0  # two contact angles match within this [deg]


def truth_names(levels: Sequence[float] = STRENGTH_LEVELS) -> tuple[str, ...]:
    return ("form", "force", *(f"strength>={s:g}" for s in levels))


def truths(g: GraspResult, levels: Sequence[float] = STRENGTH_LEVELS) -> dict[str, bool]:
    """The engine's answers for one judged grasp: form, held with friction, strength >= each level [grip_torque / l]."""
    v = g.hold.verdict.value
    answers = (v == "form", v in ("form", "force"), *(g.hold.strength_min >= s for s in levels))
    return dict(zip(truth_names(levels), answers))


def predicts_success(g: GraspResult, reading: ClosureReading, captured: bool | None = None) -> bool:
    """The reading's verdict on the push under test: two-point contact and the reading passes.

    captured: whether the push captured (default: it ended two-point; a capture pushed on under the push-on
    rule ends elsewhere and keeps its capture contacts).
    """
    captured = g.push_ending is Ending.TWO_POINT if captured is None else captured
    if not captured or len(g.capture) < 2:
        return False
    return closure_holds([c.beta_rad for c in g.capture], reading, g.scenario.mu)


@dataclass(frozen=True)
class ReadingScore:
    """One reading against one truth over n grasps.

    accuracy: share predicted right; false_successes: predicted success where
    the truth fails; false_failures: predicted failure where the truth holds
    (counts; shares of n by the properties).
    """

    reading: str
    truth: str
    n: int
    correct: int
    false_successes: int
    false_failures: int

    @property
    def accuracy(self) -> float:
        return self.correct / self.n if self.n else math.nan

    @property
    def false_success_share(self) -> float:
        return self.false_successes / self.n if self.n else math.nan

    @property
    def false_failure_share(self) -> float:
        return self.false_failures / self.n if self.n else math.nan


@dataclass(frozen=True)
class ReadingTable:
    """Every reading against every truth (:func:`reading_predictions`)."""

    scores: tuple[ReadingScore, ...]
    truths: tuple[str, ...]
    readings: tuple[str, ...]

    def score(self, reading: str, truth: str) -> ReadingScore:
        return next(s for s in self.scores if s.reading == reading and s.truth == truth)

    def best(self, truth: str) -> ReadingScore:
        """The most accurate reading for a truth (the first in the table's order on a tie)."""
        return max((self.score(r, truth) for r in self.readings), key=lambda s: s.accuracy)

    def lines(self) -> list[str]:
        head = f"{'reading':<14}" + "".join(f"{t:>18}" for t in self.truths)
        rows = [head, " " * 14 + "".join(f"{'acc  FS  FF':>18}" for _ in self.truths)]
        for r in self.readings:
            cells = [self.score(r, t) for t in self.truths]
            rows.append(f"{r:<14}" + "".join(f"{s.accuracy:>8.2f} {s.false_successes:>4} {s.false_failures:>4}"
                                             for s in cells))
        rows += [f"best for {t}: {self.best(t).reading} (accuracy {self.best(t).accuracy:.3f})" for t in self.truths]
        return rows

    def to_json(self) -> dict:
        return {"truths": list(self.truths), "readings": list(self.readings),
                "scores": [{**s.__dict__, "accuracy": s.accuracy} for s in self.scores]}


def reading_predictions(results: Sequence[GraspResult], readings: Sequence[ClosureReading] = GRASP_READINGS,
                        levels: Sequence[float] = STRENGTH_LEVELS, captured: Sequence[bool] | None = None) -> ReadingTable:
    """Each reading's prediction on the capture contacts against the engine's answers, over the judged grasps.

    captured: per result, whether its push captured (:func:`predicts_success`; default: it ended two-point).
    """
    index = judged(results)
    grasps = [results[i] for i in index]
    caps = [None] * len(grasps) if captured is None else [captured[i] for i in index]
    answers = [truths(g, levels) for g in grasps]
    names = truth_names(levels)
    scores = []
    for reading in readings:
        predicted = [predicts_success(g, reading, c) for g, c in zip(grasps, caps)]
        for truth in names:
            actual = [a[truth] for a in answers]
            scores.append(ReadingScore(reading.name, truth, len(grasps), sum(p == a for p, a in zip(predicted, actual)),
                                       sum(p and not a for p, a in zip(predicted, actual)),
                                       sum(a and not p for p, a in zip(predicted, actual))))
    return ReadingTable(tuple(scores), names, tuple(r.name for r in readings))


def own_beta(point, centre, finger: Finger | None) -> float:
    """A contact's angle [rad] in its finger's own frame (problem.md section 3.1; the left finger mirrored)."""
    if finger is Finger.LEFT:
        return contact_beta(mirror_x(np.asarray(point, float)), mirror_x(np.asarray(centre, float)))
    return contact_beta(point, centre)


MIRROR_CLASSES = ("match", "untouched", "fewer", "more", "shifted")


def mirror_class(g: GraspResult, tol_deg: float = BETA_TOL_DEG, reference: str = "capture") -> str:
    """How the other finger's closed contacts compare with the mirror of the tested finger's contacts.

    reference: 'capture' (the tested finger's contacts at the end of its push:
    the mirror the paper assumed) or 'closed' (its contacts after the close).
    Both sets are taken as contact angles in each finger's own frame, so the
    mirror image has the same angles. 'match': as many contacts, and the
    sorted angles pairwise within tol_deg; 'untouched': the other finger has
    no contact; 'fewer' / 'more': it has fewer / more contacts; 'shifted': as
    many, some angle beyond tol_deg.
    """
    if reference not in ("capture", "closed"):
        raise ValueError(f"reference={reference!r} is not valid; choose one of: capture, closed")
    other = Finger.LEFT if g.finger is Finger.RIGHT else Finger.RIGHT
    centre = g.closed.centre
    mine = ([c.beta_rad for c in g.capture] if reference == "capture" else
            [own_beta(c.point, centre, g.finger) for c in g.closed.finger_contacts(g.finger)])
    theirs = [own_beta(c.point, centre, other) for c in g.closed.finger_contacts(other)]
    if not theirs:
        return "untouched"
    if len(theirs) != len(mine):
        return "fewer" if len(theirs) < len(mine) else "more"
    diff = np.abs(np.sort(theirs) - np.sort(mine))
    return "match" if np.all(diff <= math.radians(tol_deg)) else "shifted"


@dataclass(frozen=True)
class MirrorStatistics:
    """Counts of :data:`MIRROR_CLASSES` over the grasps whose push ended two-point.

    tol_deg: the matching tolerance; reference: 'capture' or 'closed';
    deeper: grasps where the other finger's largest contact angle exceeds the
    reference's by more than tol_deg (it wraps further than the mirror).
    """

    reference: str
    tol_deg: float
    n: int
    counts: dict
    deeper: int

    @property
    def match_share(self) -> float:
        return self.counts.get("match", 0) / self.n if self.n else math.nan

    def line(self) -> str:
        parts = ", ".join(f"{c} {self.counts.get(c, 0)}" for c in MIRROR_CLASSES)
        return (f"mirror of the {self.reference} contacts within {self.tol_deg:g} deg: {parts} of {self.n} "
                f"({100 * self.match_share:.1f} % match); the other finger wraps further in {self.deeper}")


def _deeper(g: GraspResult, tol_deg: float, reference: str) -> bool:
    other = Finger.LEFT if g.finger is Finger.RIGHT else Finger.RIGHT
    centre = g.closed.centre
    theirs = [own_beta(c.point, centre, other) for c in g.closed.finger_contacts(other)]
    mine = ([c.beta_rad for c in g.capture] if reference == "capture" else
            [own_beta(c.point, centre, g.finger) for c in g.closed.finger_contacts(g.finger)])
    return bool(theirs and mine and max(theirs) > max(mine) + math.radians(tol_deg))


def mirror_statistics(results: Sequence[GraspResult], tol_deg: float = BETA_TOL_DEG,
                      reference: str = "capture") -> MirrorStatistics:
    """The mirror classes over the judged grasps whose push under test ended two-point (the paper's case)."""
    grasps = [results[i] for i in judged(results) if results[i].push_ending is Ending.TWO_POINT]
    counts = Counter(mirror_class(g, tol_deg, reference) for g in grasps)
    return MirrorStatistics(reference, tol_deg, len(grasps), {c: counts[c] for c in MIRROR_CLASSES},
                            sum(_deeper(g, tol_deg, reference) for g in grasps))
