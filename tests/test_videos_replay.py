"""The per-frame timeline: analytic pose at a common travel, engine track lookup, frame heights."""

import math

import numpy as np
import pytest

from compliant_grasp.models import ContactSite, ContactState, Ending, Finger, FingerPath, FingerResult, Status
from compliant_grasp.videos.replay import EngineTrack, end_height, frame_heights, path_pose, push_window


def _result(finger=Finger.RIGHT, first_yc=1.5, travel=0.4, n=5):
    y = np.linspace(0.0, travel, n)
    path = FingerPath(y, -0.5 * y, 0.2 * y, ("tip_stick",) * (n - 1) + ("two_point",),
                      np.zeros(n), np.zeros(n), np.ones(n), np.zeros(n))
    return FingerResult(finger, Ending.TWO_POINT, ContactSite.TIP, first_yc, travel, -0.5 * travel, 0.2 * travel,
                        (), path)


def test_path_pose_follows_the_travel_since_first_contact():
    res = _result()
    assert path_pose(res, 1.6) == (0.0, 0.0, ContactState.FREE)  # before first contact
    th1, th2, state = path_pose(res, 1.5 - 0.25)  # between recorded steps: linear in travel
    assert th1 == pytest.approx(-0.125, abs=1e-12) and th2 == pytest.approx(0.05, abs=1e-12)
    assert state is ContactState.TIP_STICK
    th1, th2, state = path_pose(res, 0.2)  # after the end: the final pose
    assert th1 == pytest.approx(-0.2, abs=1e-12) and state is ContactState.TWO_POINT


def test_path_pose_without_contact_is_the_rest_pose():
    res = FingerResult(Finger.LEFT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())
    assert path_pose(res, 0.5) == (0.0, 0.0, ContactState.FREE)


def test_engine_track_follows_the_engine_path_on_the_common_clock():
    res = _result(first_yc=1.5, travel=0.4)
    track = EngineTrack.from_result(res, push_speed=0.05)
    assert track.at(1.6) == (0.0, 0.0, 0.0, 0.0)  # before first contact: at rest
    th1, th2, w1, w2 = track.at(1.3)  # travel 0.2: th1 = -0.5 y, moving at -0.5 * 0.05 rad/s
    assert th1 == pytest.approx(-0.1, abs=1e-12) and th2 == pytest.approx(0.04, abs=1e-12)
    assert w1 == pytest.approx(-0.025, abs=1e-12) and w2 == pytest.approx(0.01, abs=1e-12)
    assert track.at(0.2) == (pytest.approx(-0.2, abs=1e-12), pytest.approx(0.08, abs=1e-12), 0.0, 0.0)
    with pytest.raises(ValueError, match="th1 has shape"):
        EngineTrack(1.0, [0.0, 0.1], [0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])


def test_frames_span_the_push_then_hold_the_end():
    h = frame_heights(1.5, 1.1, 5, 3)
    np.testing.assert_allclose(h, [1.5, 1.4, 1.3, 1.2, 1.1, 1.1, 1.1, 1.1], atol=1e-12)


def test_push_window_ends_with_the_deciding_fingers_of_both_backends():
    engine = _result(Finger.RIGHT, first_yc=1.5, travel=0.4)  # ends at yc 1.1
    analytic = _result(Finger.RIGHT, first_yc=1.5, travel=0.5)  # ends at yc 1.0
    other = _result(Finger.LEFT, first_yc=1.2, travel=0.6)  # ends at yc 0.6
    assert push_window([engine], [engine, other], 1.52) == (1.52, pytest.approx(1.1, abs=1e-12))
    assert push_window([engine, analytic], [engine, other], 1.52)[1] == pytest.approx(1.0, abs=1e-12)
    none = FingerResult(Finger.LEFT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())
    assert push_window([none], [none, other], 1.52)[1] == pytest.approx(0.6, abs=1e-12)


def test_an_engine_error_ends_where_its_path_ends():
    res = _result(first_yc=1.5, travel=0.4)
    failed = FingerResult(Finger.RIGHT, Ending.NO_CONTACT, ContactSite.TIP, 1.5, 0.0, 0.0, 0.0, (), res.path,
                          Status.ERROR, "penetration")
    assert end_height(failed) == pytest.approx(1.1, abs=1e-12)
