"""Classifying recorded pushes under readings: outcome per finger, and how the fingers combine."""

import math

import numpy as np

from compliant_grasp.models import (
    EQUATOR, TWO_POINT, ContactPoint, ContactSite, ContactState, Ending, Finger, FingerPath, FingerResult,
    FingersOption, Outcome, Status,
)


def _finger(finger, ending, yc0=1.0, travel=0.5, betas_deg=(), status=Status.OK, states=None):
    contacts = tuple(ContactPoint(ContactSite.LINK1 if i == 0 else ContactSite.LINK2, 0.0, 0.0, math.radians(b))
                     for i, b in enumerate(betas_deg))
    n = 6
    y = np.linspace(0.0, travel, n)
    path = FingerPath(y, np.zeros(n), np.zeros(n), states or (ContactState.TIP_STICK,) * n,
                      np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    first = ContactSite.NONE if ending is Ending.NO_CONTACT else ContactSite.TIP
    return FingerResult(finger, ending, first, yc0 if first is not ContactSite.NONE else math.nan,
                        travel, 0.0, 0.0, contacts, path, status, "boom" if status is Status.ERROR else "")


def test_two_point_outcome_depends_on_reading_only():
    f = _finger(Finger.RIGHT, Ending.TWO_POINT, betas_deg=(30, 80))
    assert f.outcome(TWO_POINT) is Outcome.SUCCESS
    assert f.outcome(EQUATOR) is Outcome.INCOMPLETE_CLOSURE


def test_other_endings_map_to_their_outcome():
    for ending in (Ending.DEFLECTION_LIMIT, Ending.RELEASED, Ending.JAMMED, Ending.NO_CONTACT):
        assert _finger(Finger.RIGHT, ending).outcome(EQUATOR).value == ending.value


def test_either_finger_success_counts_and_is_credited():
    from compliant_grasp.models import combine_fingers

    right = _finger(Finger.RIGHT, Ending.DEFLECTION_LIMIT, yc0=2.0)
    left = _finger(Finger.LEFT, Ending.TWO_POINT, yc0=1.0, betas_deg=(20, 40))
    assert combine_fingers(right, left, TWO_POINT, FingersOption.INDEPENDENT) == (Outcome.SUCCESS, Finger.LEFT)


def test_failure_credited_to_first_touching_finger():
    from compliant_grasp.models import combine_fingers

    right = _finger(Finger.RIGHT, Ending.RELEASED, yc0=1.0)
    left = _finger(Finger.LEFT, Ending.DEFLECTION_LIMIT, yc0=1.5)
    assert combine_fingers(right, left, TWO_POINT, FingersOption.INDEPENDENT) == (Outcome.DEFLECTION_LIMIT, Finger.LEFT)
    none = _finger(Finger.LEFT, Ending.NO_CONTACT)
    assert combine_fingers(right, none, TWO_POINT, FingersOption.INDEPENDENT) == (Outcome.RELEASED, Finger.RIGHT)


def test_common_stop_judges_the_later_finger_when_the_first_ends():
    from compliant_grasp.models import combine_fingers

    # right ends first (centre at 1.0 - 0.1 = 0.9); left would reach two-point only at centre 0.8 - 0.5 = 0.3
    right = _finger(Finger.RIGHT, Ending.DEFLECTION_LIMIT, yc0=1.0, travel=0.1)
    left = _finger(Finger.LEFT, Ending.TWO_POINT, yc0=0.8, travel=0.5, betas_deg=(10, 30))
    assert combine_fingers(right, left, TWO_POINT, FingersOption.INDEPENDENT)[0] is Outcome.SUCCESS
    # under common_stop the robot stops at centre 0.9, before the left finger touches (0.8)
    assert combine_fingers(right, left, TWO_POINT, FingersOption.COMMON_STOP) == (Outcome.DEFLECTION_LIMIT, Finger.RIGHT)
    # touching but not yet two-point when the robot stops: no closure
    left_touching = _finger(Finger.LEFT, Ending.TWO_POINT, yc0=0.95, travel=0.5, betas_deg=(10, 30))
    outcome, _ = combine_fingers(right, left_touching, TWO_POINT, FingersOption.COMMON_STOP)
    assert outcome is Outcome.DEFLECTION_LIMIT
    right_late = _finger(Finger.RIGHT, Ending.RELEASED, yc0=0.7, travel=0.05)  # stops at 0.65
    judged = combine_fingers(right_late, left_touching, TWO_POINT, FingersOption.COMMON_STOP)
    assert judged == (Outcome.INCOMPLETE_CLOSURE, Finger.LEFT)


def test_engine_error_is_never_an_outcome():
    from compliant_grasp.models import combine_fingers

    bad = _finger(Finger.RIGHT, Ending.TWO_POINT, betas_deg=(10, 100), status=Status.ERROR)
    good = _finger(Finger.LEFT, Ending.TWO_POINT, betas_deg=(10, 100))
    assert bad.outcome(TWO_POINT) is None
    assert combine_fingers(bad, good, TWO_POINT, FingersOption.INDEPENDENT) == (None, Finger.RIGHT)


def test_path_state_lookup():
    states = (ContactState.TIP_STICK,) * 3 + (ContactState.TIP_SLIDE,) * 3
    f = _finger(Finger.RIGHT, Ending.RELEASED, travel=0.5, states=states)
    assert f.path.state_at(-0.1) is ContactState.FREE
    assert f.path.state_at(0.05) is ContactState.TIP_STICK
    assert f.path.state_at(0.45) is ContactState.TIP_SLIDE
