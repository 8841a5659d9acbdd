"""The engine's rigid verdicts against theory, every disagreement classed, on hand-made records."""

import numpy as np
import pytest

from compliant_grasp.analysis.evaluation.grasp_agreement import CAUSES, near_links, verdict_agreement
from compliant_grasp.models import Finger, HoldResult, verdict_of

from grasp_records import CENTRE, R, contact, failed, record, wedge

RIGHT, LEFT = Finger.RIGHT, Finger.LEFT


def test_consistent_records_agree_in_full():
    results = [
        record([contact(RIGHT, 0.0), contact(RIGHT, 120.0), contact(LEFT, 120.0)]),  # form
        wedge(30.0),  # mu* = cot 30 = 1.73 < 2: force
        record([contact(RIGHT, 0.1), contact(RIGHT, 5.0), contact(LEFT, 0.1), contact(LEFT, 5.0)]),  # none
        failed(),
    ]
    a = verdict_agreement(results)
    assert (a.judged, a.errors, a.agree) == (3, 1, 3)
    assert [r.engine for r in a.rows] == ["form", "force", "none"]
    assert all(r.directions_agree == 1.0 for r in a.rows) and not a.disagreements()
    assert a.confusion == {"force": {"force": 1}, "form": {"form": 1}, "none": {"none": 1}}
    assert set(a.causes) == set(CAUSES) and sum(a.causes.values()) == 0


def test_a_contact_without_force_that_decides_is_extra():
    """A wedge plus a touch-band contact on top: theory reads form with it, force (the engine's) without."""
    rec = record([contact(RIGHT, 30.0), contact(LEFT, 30.0), contact(RIGHT, 180.0, force=0.0)], verdict="force")
    (row,) = verdict_agreement([rec]).rows
    assert (row.engine, row.theory, row.cause) == ("force", "form", "contact_extra")


def test_a_face_within_hold_distance_is_a_missing_contact():
    """Both contacts above the equator push the disc down; the face, 0.005 l below it, is not recorded;
    the engine held it (form). With the face theory says form too."""
    centre = (3.0, R + 0.005)  # beyond both fingers' reach, touching nothing but the face nearly
    rec = record([contact(RIGHT, 100.0, centre=centre), contact(LEFT, 100.0, centre=centre)], verdict="form",
                 centre=centre, mu=0.1)
    (near,) = near_links(rec, rec.options.hold_distance)
    assert near.site == "face" and near.normal == (0.0, 1.0)
    (row,) = verdict_agreement([rec]).rows
    assert (row.engine, row.theory, row.cause) == ("form", "none", "contact_missing")


def test_no_link_is_near_a_far_object():
    assert near_links(wedge(30.0), 0.01) == []


def test_mu_near_critical_is_near_degenerate():
    rec = wedge(30.0, mu=1.8, verdict="none")  # mu* = 1.732: mu / mu* = 1.04
    (row,) = verdict_agreement([rec]).rows
    assert (row.theory, row.cause) == ("force", "near_degenerate")


DOWN = 12  # the direction 270 deg: the disturbance pushes the disc into the wedge, held frictionless by theory


def _let_go_downwards(displacement):
    rec = wedge(45.0)  # mu* = 1, mu = 2: far from the boundary, normal gap 270 deg
    h = rec.hold
    force = tuple(displacement if k == DOWN else d for k, d in enumerate(h.displacement_force))
    held = tuple(k != DOWN for k in range(len(h.angles)))
    hold = HoldResult(h.angles, h.displacement_form, force, h.held_form, held, verdict_of(h.held_form, held),
                      h.strength, h.strength_min)
    return rec.__class__(**{**rec.__dict__, "hold": hold})


def test_a_wedge_let_go_where_only_friction_holds_is_preload():
    """The wedge let go sideways (direction 0, which theory holds only with friction): the preload cause."""
    rec = wedge(45.0, verdict="none")
    assert not rec.hold.held_force[0] and all(rec.hold.held_force[1:])
    (row,) = verdict_agreement([rec]).rows
    assert (row.engine, row.theory, row.cause) == ("none", "force", "preload")


def test_a_direction_just_over_the_hold_distance_is_threshold():
    (row,) = verdict_agreement([_let_go_downwards(0.015)]).rows
    assert (row.engine, row.theory, row.cause) == ("none", "force", "threshold")
    assert row.directions_agree == pytest.approx(1.0 - 1.0 / 32.0)


def test_a_direction_far_over_the_hold_distance_is_unexplained():
    a = verdict_agreement([_let_go_downwards(0.5)])
    assert a.rows[0].cause == "unexplained" and a.causes["unexplained"] == 1 and a.share == 0.0
    assert "unexplained" in "\n".join(a.lines())


def test_mirror_symmetric_records_give_mirror_symmetric_rows():
    left = record([contact(RIGHT, 10.0), contact(LEFT, 35.0), contact(LEFT, 150.0)])
    right = record([contact(LEFT, 10.0), contact(RIGHT, 35.0), contact(RIGHT, 150.0)])
    a, b = verdict_agreement([left, right]).rows
    assert (a.engine, a.theory, a.directions_agree) == (b.engine, b.theory, b.directions_agree)
    angles = np.asarray(left.hold.angles)
    mirror = {round(float(t), 9): k for k, t in enumerate(np.mod(np.pi - angles, 2 * np.pi))}
    for k, t in enumerate(angles):
        assert left.hold.held_force[k] == right.hold.held_force[mirror[round(float(t), 9)]]
    assert CENTRE[0] == 0.0  # the mirror in the y axis maps the disc onto itself
