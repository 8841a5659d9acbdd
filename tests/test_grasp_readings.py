"""The closure readings as predictions of the engine's grasp test, and the mirror statistics, on hand-made records."""

import pytest

from compliant_grasp.analysis.evaluation.grasp_readings import (
    GRASP_READINGS, mirror_class, mirror_statistics, reading_predictions,
)
from compliant_grasp.models import Ending, Finger

from grasp_records import contact, failed, record

RIGHT, LEFT = Finger.RIGHT, Finger.LEFT
HOLD = [contact(RIGHT, 0.0), contact(RIGHT, 120.0), contact(LEFT, 120.0)]  # the closed contacts (not read here)


def _four():
    return [
        record(HOLD, verdict="form", strength=3.0, capture_deg=(10.0, 100.0)),  # past the equator
        record(HOLD, verdict="none", strength=0.2, capture_deg=(0.1, 4.0)),  # the flattened finger
        record(HOLD, verdict="force", strength=1.5, capture_deg=(20.0, 40.0)),  # 40 > 90 - atan 2 = 26.6
        record(HOLD, verdict="form", strength=0.7, capture_deg=(30.0,), ending=Ending.DEFLECTION_LIMIT),
        failed(),
    ]


def test_reading_table_by_hand():
    t = reading_predictions(_four())
    assert t.readings[:2] == ("two_point", "equator") and t.readings[-1] == "force" and len(t.readings) == 20
    assert t.truths == ("form", "force", "strength>=0.5", "strength>=1", "strength>=2")
    expected = {  # (correct, false successes, false failures) of 4
        ("two_point", "form"): (1, 2, 1), ("equator", "form"): (3, 0, 1), ("force", "form"): (2, 1, 1),
        ("two_point", "force"): (2, 1, 1), ("equator", "force"): (2, 0, 2), ("force", "force"): (3, 0, 1),
        ("force", "strength>=1"): (4, 0, 0), ("beta_min=5", "force"): (3, 0, 1),  # 4 deg < 5: a failure
    }
    for (reading, truth), (correct, fs, ff) in expected.items():
        s = t.score(reading, truth)
        assert (s.n, s.correct, s.false_successes, s.false_failures) == (4, correct, fs, ff), (reading, truth)
    assert t.best("form").reading == "equator" and t.best("form").accuracy == 0.75
    # beta_min=5 ... 35 read these four as force does; the first of the tie in the table's order is named
    assert t.best("force").reading == "beta_min=5" and t.best("force").accuracy == t.score("force", "force").accuracy
    assert len(t.lines()) == 2 + len(GRASP_READINGS) + 5


def _other(finger, betas_deg, capture=(20.0, 60.0)):
    other = LEFT if finger is RIGHT else RIGHT
    contacts = [contact(finger, b) for b in capture] + [contact(other, b) for b in betas_deg]
    return record(contacts, finger=finger, capture_deg=capture)


def test_mirror_classes():
    assert mirror_class(_other(RIGHT, (21.0, 57.0))) == "match"
    assert mirror_class(_other(LEFT, (20.0, 60.0))) == "match"  # the left finger's angles in its own frame
    assert mirror_class(_other(RIGHT, (21.0, 57.0)), tol_deg=2.0) == "shifted"
    assert mirror_class(_other(RIGHT, ())) == "untouched"
    assert mirror_class(_other(RIGHT, (60.0,))) == "fewer"
    assert mirror_class(_other(RIGHT, (5.0, 20.0, 60.0))) == "more"
    assert mirror_class(_other(RIGHT, (20.0, 95.0))) == "shifted"
    with pytest.raises(ValueError, match="reference"):
        mirror_class(_other(RIGHT, ()), reference="paper")


def test_mirror_statistics_count_the_two_point_grasps():
    results = [_other(RIGHT, (21.0, 57.0)), _other(LEFT, (20.0, 95.0)), _other(RIGHT, ()), failed(),
               record(HOLD, ending=Ending.JAMMED)]
    m = mirror_statistics(results)
    assert (m.n, m.counts["match"], m.counts["shifted"], m.counts["untouched"], m.deeper) == (3, 1, 1, 1, 1)
    assert m.match_share == pytest.approx(1 / 3)
    closed = mirror_statistics(results, reference="closed")  # the tested finger's closed contacts = its capture here
    assert closed.counts == m.counts
