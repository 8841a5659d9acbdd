"""The engine's grasp test (problem.md section 8): close, rigid hold, compliant hold.

One small sample of pushes is closed once (module fixture); the rigid holds are
then re-run on the same closed states with the test force, the threshold and
the preload changed. Physical checks: a grasp wrapped past the equator by both
fingers is form-closed; a mirror-symmetric grasp gives mirror-symmetric
displacements; fewer than three contacts never form-close a circle in the
plane; the flattened finger of issue 31's example does not form-close.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from compliant_grasp.models import (
    EngineOptions, Finger, FingerDesign, GraspObject, GraspOptions, HoldVerdict, ParameterError, Scenario, Status,
    TWO_POINT, verdict_of,
)
from compliant_grasp.sim import grasp_trial, grasp_trials, run_trials
from compliant_grasp.sim import grasp_phases as phases
from compliant_grasp.sim.grasp import _grasps_of

ENGINE = EngineOptions()
OPTIONS = GraspOptions()
# (phi1, phi2, k1/k2, r, xc): the paper's optimum centred (both fingers reach the face and wrap past the
# equator), off centre, near its edge, and the flattened finger of issue 31 (capture contacts at beta 0 and 5 deg)
SAMPLE = [(25, 45, 0.1, 0.9, 0.0), (25, 45, 0.1, 0.9, 0.3), (25, 45, 0.1, 0.9, 0.6), (30, 5, 0.1, 0.9, 0.96)]
FLAT = SAMPLE[3]
FLIP_SHARE_MAX = 0.2  # verdicts a halved or doubled test force or threshold may flip, at most


@pytest.fixture(scope="module")
def sample():
    """The sample's trials, their grasps, and each grasp's closed state (one push and one close per grasp)."""
    specs = [(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario()) for p1, p2, k, r, xc in SAMPLE]
    trials = sorted((t for group in run_trials(specs, ENGINE) for t in group), key=lambda t: t.obj.xc)
    items = [(t, f, g) for t in trials for f, g in _grasps_of(t, ENGINE)]
    grasps = [g for _, _, g in items]
    theta, cy, err_push = phases.push_to_stop(grasps, ENGINE)
    closed, sensed, adr, err_close = phases.close(grasps, theta, cy, ENGINE, OPTIONS)
    assert not any(err_push) and not any(err_close), (err_push, err_close)
    dists = np.stack([np.where(sensed[:, adr[s]] > 0, sensed[:, adr[s] + 4], 0.0) for s in phases.SENSORS], axis=1)
    centres = np.stack([[g.xc for g in grasps], cy], axis=1)
    return dict(items=items, grasps=grasps, closed=closed, dists=dists, centres=centres, sensed=sensed, adr=adr)


def _verdicts(sample, options: GraspOptions) -> list[HoldVerdict]:
    args = (sample["grasps"], sample["closed"], sample["dists"], sample["centres"], ENGINE, options)
    d0, e0 = phases.rigid_hold(*args, frictionless=True)
    d1, e1 = phases.rigid_hold(*args, frictionless=False)
    assert not any(e0) and not any(e1)
    return [verdict_of(a < options.hold_distance, b < options.hold_distance) for a, b in zip(d0, d1)]


@pytest.fixture(scope="module")
def base_verdicts(sample):
    return _verdicts(sample, OPTIONS)


@pytest.fixture(scope="module")
def centred():
    """The paper's optimum with the object on the centreline: both grasp tests, in full (compliant hold too)."""
    trial, results = grasp_trial(FingerDesign(25, 45, 0.1), GraspObject(0.9, 0.0), Scenario(), ENGINE, OPTIONS)
    return trial, results


def test_wrapped_past_the_equator_by_both_fingers_is_form(centred):
    _, results = centred
    assert [g.finger for g in results] == [Finger.RIGHT, Finger.LEFT]
    for g in results:
        assert g.status is Status.OK, g.message
        c = g.closed
        for finger, side in ((Finger.RIGHT, 1.0), (Finger.LEFT, -1.0)):
            # a contact above the centre's height on each side: past the equator
            assert any(k.point[1] > c.centre[1] and side * (k.point[0] - c.centre[0]) > 0
                       for k in c.finger_contacts(finger)), c.contacts
        assert g.hold.verdict is HoldVerdict.FORM, g.hold.displacement_form
        assert max(g.hold.displacement_form) < OPTIONS.hold_distance


def test_mirror_symmetric_grasp_gives_mirror_symmetric_displacements(centred):
    _, results = centred
    n = OPTIONS.directions
    mirror = [(n // 2 - k) % n for k in range(n)]  # direction t -> 180 deg - t (x -> -x)
    for g in results:
        assert abs(g.closed.centre[0]) < 1e-9
        for values in (g.hold.displacement_form, g.hold.displacement_force):
            v = np.array(values)
            np.testing.assert_allclose(v, v[mirror], rtol=0.05, atol=2e-5)
        s = np.array(g.hold.strength)
        assert np.array_equal(np.isinf(s), np.isinf(s[mirror]))
    # the two fingers' grasp tests start from the same state: the same closed contacts, mirrored
    right, left = results
    for a, b in zip(right.closed.contacts, left.closed.contacts):
        assert a.site == b.site and a.finger == b.finger
    np.testing.assert_allclose(right.closed.points(), left.closed.points(), atol=1e-9)


def test_fewer_than_three_contacts_never_form_close(sample, base_verdicts):
    """Translations in the plane need at least three normals to span them positively."""
    verdicts = base_verdicts
    fewer = 0
    for verdict, row in zip(verdicts, sample["sensed"]):
        if sum(row[sample["adr"][s]] > 0 for s in phases.SENSORS) < 3:
            fewer += 1
            assert verdict is not HoldVerdict.FORM
    assert fewer >= 1  # the sample has such grasps: the flattened finger's


def test_the_flattened_finger_captures_at_the_bottom_and_does_not_form_close(sample, base_verdicts):
    for (trial, finger, g), verdict in zip(sample["items"], base_verdicts):
        if (g.design.phi1_deg, g.design.phi2_deg, g.xc) != (FLAT[0], FLAT[1], FLAT[4]):
            continue
        pushed = trial.right if finger is Finger.RIGHT else trial.left
        assert pushed.outcome(TWO_POINT).value == "success"
        assert all(c.beta_deg < 6.0 for c in pushed.contacts), pushed.contacts
        assert verdict is not HoldVerdict.FORM
        return
    pytest.fail("the flattened finger's push was not grasp-tested")


def test_halved_and_doubled_force_and_threshold_flip_few_verdicts(sample, base_verdicts):
    base = base_verdicts
    n = len(base)
    for change in (dict(test_force=0.5), dict(test_force=2.0), dict(hold_distance=0.005), dict(hold_distance=0.02)):
        changed = _verdicts(sample, OPTIONS.replace(**change))
        flips = sum(a is not b for a, b in zip(base, changed))
        assert flips / n <= FLIP_SHARE_MAX, (change, base, changed)


def test_the_preload_changes_no_form_verdict(sample, base_verdicts):
    """Without friction a stored grip resists nothing the normals cannot: residual_grip 0, 0.05 and 1 agree."""
    form = [v is HoldVerdict.FORM for v in base_verdicts]
    for share in (0.05, 1.0):
        changed = _verdicts(sample, OPTIONS.replace(residual_grip=share))
        assert [v is HoldVerdict.FORM for v in changed] == form, share


def test_friction_holds_only_what_the_normals_hold_without_a_preload(sample, base_verdicts):
    """Welded fingers squeeze only with a stored grip: with none, mu = 2 adds no direction to mu = 0 on this
    sample (where the push's own geometry wedges the object it can: 10/25 at xc 0.4, problem.md section 8.6)."""
    args = (sample["grasps"], sample["closed"], sample["dists"], sample["centres"], ENGINE)
    free = OPTIONS.replace(force_preload=0.0)
    d0, _ = phases.rigid_hold(*args, free, frictionless=True)
    d1, _ = phases.rigid_hold(*args, free, frictionless=False)
    np.testing.assert_array_equal(d0 < OPTIONS.hold_distance, d1 < OPTIONS.hold_distance)
    # with the grip's preload, friction holds the captured grasps in every direction (issue 31's prototype)
    assert sum(v is HoldVerdict.FORCE for v in base_verdicts) >= 3


def test_grasp_trials_are_deterministic_and_independent_of_the_chunk(sample):
    trials = [t for t, _, _ in sample["items"]][:2]
    trials = list(dict.fromkeys(trials))  # one trial can carry two grasps
    quick = OPTIONS.replace(max_force=1.0, close_time=3.0)
    one = [g.to_json() for g in grasp_trials(trials, ENGINE, quick, chunk=1)]
    many = [g.to_json() for g in grasp_trials(trials, ENGINE, quick, chunk=8)]
    assert one == many


@pytest.mark.parametrize("field, value, text", [
    ("directions", 8, "GraspOptions.directions=8 is out of range; valid: an integer in [12, 360]"),
    ("residual_grip", 1.5, "GraspOptions.residual_grip=1.5 is out of range; valid: [0, 1]"),
    ("test_force", 0.0, "GraspOptions.test_force=0.0 is out of range; valid: (0, 100]"),
    ("hold_distance", math.nan, "GraspOptions.hold_distance=nan must be a finite real number"),
])
def test_bad_grasp_options_name_the_field_and_range(field, value, text):
    with pytest.raises(ParameterError) as err:
        GraspOptions(**{field: value})
    assert str(err.value) == text
