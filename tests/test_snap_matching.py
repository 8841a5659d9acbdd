"""The settled snap-matching rule (problem.md section 7.6): one contact site, settled configurations within
SNAP_CONFIG_TOL, and the analytic snaps too small for the engine to see counted apart."""

import math

import pytest

from compliant_grasp.analysis.evaluation import (
    SNAP_CONFIG_TOL, Scans, rest_site, seen_by_the_engine, settled_gap, snap_matches,
)
from compliant_grasp.analysis.store import StoredTrial
from compliant_grasp.models import (
    QUICK_GRID, ContactSite, ContactState, EngineOptions, Ending, Finger, FingerDesign, FingerResult, GraspObject,
    Link1Policy, Scenario, SnapEvent,
)
from compliant_grasp.sim import detect

S = ContactState


def _event(th1_after, th2_after, landed, jump=0.6):
    return SnapEvent(0.3, th1_after, th2_after + jump, th1_after, th2_after, landed)


def test_a_rest_site_ignores_sliding_and_sticking_but_not_the_site():
    assert rest_site(S.TIP_STICK) == rest_site(S.TIP_SLIDE) == "tip"
    assert rest_site(S.LINK2_ROLL) == rest_site(S.LINK2_SLIDE) == "link2"
    assert rest_site(S.FREE) == "none" and rest_site(S.TWO_POINT) == "two_point"
    assert len({rest_site(s) for s in (S.TIP_SLIDE, S.LINK2_SLIDE, S.LINK1_SLIDE, S.FREE, S.TWO_POINT)}) == 5


def test_the_tolerance_is_applied_to_both_joints_as_stated():
    tol = SNAP_CONFIG_TOL
    a = _event(-0.1, 0.0, S.TIP_SLIDE)
    assert settled_gap(a, _event(-0.1 + 0.99 * tol, 0.0, S.TIP_STICK)) <= tol  # a stick at rest is the same rest
    assert settled_gap(a, _event(-0.1, -1.01 * tol, S.TIP_SLIDE)) > tol
    assert settled_gap(a, _event(-0.1 + 1.01 * tol, 0.0, S.TIP_SLIDE)) > tol
    assert settled_gap(a, _event(-0.1, 0.0, S.LINK2_SLIDE)) == math.inf  # another site never matches
    assert settled_gap(a, _event(-0.1 + 0.5 * tol, 0.5 * tol, S.TIP_SLIDE)) == pytest.approx(0.5 * tol)


def test_the_smallest_seen_jump_is_the_relaxations_peak_rate_at_the_opening_threshold():
    inertia, speed = EngineOptions().joint_inertia, Scenario().push_speed
    x0 = detect.smallest_seen_jump(speed, inertia)
    assert x0 == pytest.approx(0.2718, abs=1e-3)
    # a critically damped joint released x0 off rest: x = x0 (1 + w t) exp(-w t); its peak rate x0 w / e
    w = 1.0 / math.sqrt(inertia)
    t = [k * 1e-4 for k in range(5000)]
    peak = max(x0 * w * w * s * math.exp(-w * s) for s in t)
    assert peak == pytest.approx(detect.SNAP_RATE_FACTOR * speed, rel=1e-4)
    assert seen_by_the_engine(_event(0.0, 0.0, S.FREE, jump=1.01 * x0), speed)
    assert not seen_by_the_engine(_event(0.0, 0.0, S.FREE, jump=0.99 * x0), speed)


def _scans(backend, right, left=None):
    d, o, s = FingerDesign(45, 45, 0.1), GraspObject(0.5, 0.4), Scenario()
    left = left or FingerResult(Finger.LEFT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())
    t = StoredTrial("k", backend, d, o, s, "", "", right, left)
    return Scans(backend, Link1Policy.PUSH, "", QUICK_GRID, {(45.0, 45.0, 0.1, 0.5): {0.4: t}})


def _push(*snaps):
    return FingerResult(Finger.RIGHT, Ending.TWO_POINT, ContactSite.TIP, 1.0, 0.5, 0.0, 0.0, (), snaps=snaps)


def test_snap_matches_counts_settled_pairs_and_unseen_snaps():
    big = _event(-0.1, 0.0, S.TIP_SLIDE)
    engine_late = SnapEvent(0.36, -0.5, 0.6, -0.1 + 0.5 * SNAP_CONFIG_TOL, 0.0, S.TIP_SLIDE, 0.4)
    m = snap_matches(_scans("analytic", _push(big)), _scans("engine", _push(engine_late)))
    assert (m.pushes, m.both, m.settled, m.matched) == (1, 1, 1, 0)  # settled alike, 0.06 l apart
    assert m.after_gap_deg == pytest.approx((math.degrees(0.5 * SNAP_CONFIG_TOL),))
    far = SnapEvent(0.36, -0.5, 0.6, -0.1 + 2 * SNAP_CONFIG_TOL, 0.0, S.TIP_SLIDE, 0.4)
    assert snap_matches(_scans("analytic", _push(big)), _scans("engine", _push(far))).settled == 0
    small = _event(-0.1, 0.0, S.TIP_SLIDE, jump=0.1)
    m = snap_matches(_scans("analytic", _push(small)), _scans("engine", _push()))
    assert (m.only_first, m.unseen_events, m.unseen_pushes) == (1, 1, 1)
    m = snap_matches(_scans("analytic", _push(small, big)), _scans("engine", _push()))
    assert (m.only_first, m.unseen_events, m.unseen_pushes) == (1, 1, 0)


def test_the_settled_travel_round_trips_through_the_store_and_older_rows_read_without_it():
    from compliant_grasp.analysis.store.packing import _snaps_text, parse_snaps

    engine = SnapEvent(0.34, -0.49, 0.76, -0.155, -0.003, S.TIP_SLIDE, 0.384)
    analytic = SnapEvent(0.3326, -0.488, 0.78, -0.138, -0.004, S.TIP_SLIDE)
    assert parse_snaps(_snaps_text([engine, analytic])) == (engine, analytic)
    assert engine.rest_travel == 0.384 and analytic.rest_travel == analytic.travel
    older = '[[0.3326, -0.488, 0.78, -0.138, -0.004, "tip_stick"]]'
    assert parse_snaps(older) == (SnapEvent(0.3326, -0.488, 0.78, -0.138, -0.004, S.TIP_STICK),)
