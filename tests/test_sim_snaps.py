"""The engine records its snaps (problem.md section 7): seen where equilibrium is lost, with the analytic event's fields."""

import math

import numpy as np
import pytest

from compliant_grasp import sim
from compliant_grasp.models import ContactState, EngineOptions, FingerDesign, GraspObject, Scenario, SnapEvent
from compliant_grasp.sim import detect

ENGINE = EngineOptions()
SNAPPING = (FingerDesign(50, 20, 0.1), GraspObject(0.9, 0.55))


@pytest.fixture(scope="module")
def snapping_push():
    return sim.run_trial(*SNAPPING, Scenario(), options=ENGINE).right


def test_tip_losing_its_cone_snaps_link2_back(snapping_push):
    """50/20, k1/k2 0.1, r/l 0.9, xc 0.55: the sticking tip reaches its cone near travel 0.33, and link 2
    springs back from about 45 deg of deflection to within a few deg of straight, sliding on it once settled."""
    snaps = snapping_push.snaps
    assert len(snaps) == 1
    (s,) = snaps
    assert isinstance(s, SnapEvent)
    assert 0.32 < s.travel < 0.36
    assert 40 < math.degrees(s.th2_before) < 50
    assert abs(math.degrees(s.th2_after)) < 10
    assert s.landed is ContactState.TIP_SLIDE
    # the jump is fast against the push: joint 2 moved by more than the minimum jump
    assert abs(s.th2_after - s.th2_before) > detect.SNAP_MIN_JUMP
    # the engine's finger snaps whatever the analytic option says: jam_rule does not change it
    stop = sim.run_trial(*SNAPPING, Scenario(jam_rule="stop"), options=ENGINE).right
    assert stop.snaps == snaps and stop.ending is snapping_push.ending


def test_snap_fields_match_the_recorded_path(snapping_push):
    """The path has a point where the snap opens (travel, th before) and where it closes (th after, landing)."""
    path = snapping_push.path
    (s,) = snapping_push.snaps
    start = np.flatnonzero(path.y == s.travel)
    assert start.size == 1
    k = int(start[0])
    assert (path.th1[k], path.th2[k]) == (s.th1_before, s.th2_before)
    after = [m for m in range(k + 1, len(path)) if (path.th1[m], path.th2[m]) == (s.th1_after, s.th2_after)]
    assert len(after) == 1 and path.y[after[0]] == s.settled_travel > s.travel
    # the jump itself is fast against the push: it springs most of the way within the first 0.02 l
    m = after[0]
    early = int(np.searchsorted(path.y, s.travel + 0.02))
    assert abs(path.th2[early] - path.th2[k]) > 0.8 * abs(s.th2_after - s.th2_before)
    # it closes once settled: over the last path step, inside the settling window, the joints turn at the push's scale
    rates = np.abs([path.th1[m] - path.th1[m - 1], path.th2[m] - path.th2[m - 1]]) / (path.y[m] - path.y[m - 1])
    assert rates.max() <= detect.SETTLE_RATE_FACTOR
    window = detect.SETTLE_TIME_CONSTANTS * math.sqrt(ENGINE.joint_inertia) * Scenario().push_speed
    assert s.settled_travel - s.travel > window
    # before it the tip held on quasi-statically: slower than the threshold between path points
    before = slice(max(0, k - 20), k)
    rates = np.abs(np.diff(path.th2[before])) / np.diff(path.y[before])
    assert rates.max() < detect.SNAP_RATE_FACTOR


@pytest.mark.parametrize("case", [(25, 45, 0.1, 0.9, 0.4), (45, 45, 1.0, 0.1, 0.3)])
def test_quasi_static_push_records_no_snap(case):
    """Pushes that stay on one equilibrium branch to the end (two-point contact; link 1 onto the face)."""
    p1, p2, k, r, xc = case
    f = sim.run_trial(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario(), options=ENGINE).right
    assert f.snaps == ()
    rates = np.abs(np.diff(np.stack([f.path.th1, f.path.th2]), axis=1)) / np.diff(f.path.y)
    assert rates.max() < detect.SNAP_RATE_FACTOR
