"""One trial's grasp row from its push and its finger grasp tests (:func:`grasp_row`), for every stop rule."""

from __future__ import annotations

import math
from collections.abc import Sequence

from compliant_grasp.analysis.store.grasp_packing import grasp_result
from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.models import (
    TWO_POINT, Finger, FingerResult, FingersOption, GraspResult, HoldVerdict, Spec, Status, TrialResult,
)

_RANK = {HoldVerdict.FORM: 0, HoldVerdict.FORCE: 1, HoldVerdict.NONE: 2}


def finger_json(f: FingerResult) -> dict:
    """A push finger's reading-free record (ending, first contact, contacts with beta [rad]) as JSON data."""
    return {"ending": f.ending.value, "first_contact": f.first_contact.value, "yc0": _finite_or_none(f.first_contact_yc),
            "travel": _finite_or_none(f.travel), "th1": _finite_or_none(f.theta1), "th2": _finite_or_none(f.theta2),
            "status": f.status.value, "contacts": [[c.site.value, c.x, c.y, c.beta_rad] for c in f.contacts]}


def _finite_or_none(v: float) -> float | None:
    return float(v) if v is not None and math.isfinite(v) else None


def grasp_row(spec: Spec, stop_rule: str, push: TrialResult, tests: Sequence[GraspResult],
              wall_s: float = 0.0, reused: Sequence[dict] = (), extra: dict | None = None) -> GraspRow:
    """One trial's row: its push, and the grasp tests of the fingers whose push touched the object.

    The trial's verdict is the best of its fingers' (form, then force, then none) and its strength the larger
    (each finger's push stops the robot where it ends, so each finger's grasp is a grasp the robot can make).
    An engine error in the push or in any test makes the row an error (no verdict).
    reused: tests taken from another stored row as its JSON (``GraspResult.to_json``), counted as the simulated
    ones; extra: more record fields (the push-on rule's).
    """
    design, obj, scenario = spec
    outcome, finger = push.outcome_under(TWO_POINT, FingersOption.INDEPENDENT)
    deciding = push.right if finger is Finger.RIGHT else push.left
    tests = [*tests, *(grasp_result(t, design, obj, scenario) for t in reused)]
    order = {Finger.RIGHT: 0, Finger.LEFT: 1}
    records = sorted([*((t.finger, t.to_json()) for t in tests[:len(tests) - len(reused)]),
                      *((Finger(t["finger"]), t) for t in reused)], key=lambda p: order[p[0]])
    errors = [t.message for t in tests if t.status is Status.ERROR]
    status = Status.ERROR if push.status is Status.ERROR or errors else Status.OK
    message = "; ".join(m for m in (push.message, *errors) if m)
    good = [t for t in tests if t.status is Status.OK and t.hold is not None]
    verdict, strength = None, math.nan
    if good and status is Status.OK:
        verdict = min((t.hold.verdict for t in good), key=_RANK.__getitem__).value
        strength = max(t.hold.strength_min for t in good)
    record = {"push": {"right": finger_json(push.right), "left": finger_json(push.left)},
              "tests": [r for _, r in records], **(extra or {})}
    return GraspRow(design, obj, scenario, stop_rule, outcome, finger, deciding.first_contact, bool(tests), status,
                    message, verdict, strength, wall_s, record)
