"""The one closure test (problem.md section 3) and its named readings."""

import math

import pytest

import numpy as np

from compliant_grasp.models import (
    EQUATOR, FORCE, TWO_POINT, ClosureReading, ContactPoint, ContactSite, Ending, Finger, FingerResult, FingersOption,
    GraspObject, ParameterError, Scenario, TrialResult, closure_holds, force_closed, form_closed, mirrored_contacts,
)

D = math.radians


def test_two_point_passes_any_two_point_contact():
    assert closure_holds([D(10), D(20)], TWO_POINT)
    assert closure_holds([D(-30), D(5)], TWO_POINT)


@pytest.mark.parametrize(
    "betas_deg, expected",
    [
        ((30, 100), True),  # one contact beyond the equator, one below: encloses > 180 deg with the mirror
        ((30, 89), False),  # both below the equator: the four contacts fit in a half circle
        ((95, 120), False),  # both above: the mirrored set fits in the upper half circle
        ((90, 90.0001), False),  # min(beta) must be strictly below 90
        ((-10, 90.5), True),
    ],
)
def test_equator_reading(betas_deg, expected):
    assert closure_holds([D(b) for b in betas_deg], EQUATOR) is expected


def test_beta_min_family_between_two_point_and_equator():
    betas = [D(20), D(60)]
    assert closure_holds(betas, ClosureReading(0.0))
    assert closure_holds(betas, ClosureReading(59.0))
    assert not closure_holds(betas, ClosureReading(60.0))
    assert not closure_holds(betas, EQUATOR)


def test_equator_matches_half_circle_geometry():
    """equator == the four mirrored contacts lie in no closed half circle, checked by brute force."""
    grid = [D(b) for b in range(-170, 180, 7)]
    for b1 in grid:
        for b2 in grid:
            pts = [b1, b2, -b1, -b2]
            # contained in a closed half circle <=> some direction has all points within 90 deg of it
            contained = any(
                all(math.cos(p - c) >= -1e-12 for p in pts) for c in [D(x / 4) for x in range(0, 1440)]
            )
            if 0 <= min(b1, b2) and max(b1, b2) <= math.pi:
                assert closure_holds([b1, b2], EQUATOR) is (not contained), (math.degrees(b1), math.degrees(b2))


def test_reading_names_round_trip():
    for text in ("two_point", "equator", "beta_min=30", "beta_min=12.5", "force"):
        assert ClosureReading.parse(text).name == text
    assert ClosureReading.parse("beta_min=90") == EQUATOR


@pytest.mark.parametrize("text", ["beta_min=95", "beta_min=-1", "beta_min=abc", "half", "beta_min=nan", "force=2"])
def test_bad_readings_rejected(text):
    with pytest.raises(ParameterError, match="closure|beta_min"):
        ClosureReading.parse(text)


def test_closure_needs_two_contacts():
    with pytest.raises(ValueError, match="two-point"):
        closure_holds([D(100)], EQUATOR)


def test_force_reading_names_and_rejects_a_threshold():
    assert ClosureReading.parse("force") == FORCE and FORCE.name == "force" and FORCE != TWO_POINT
    with pytest.raises(ParameterError, match="force takes no beta_min"):
        ClosureReading(30.0, friction=True)


def test_force_reading_needs_mu():
    with pytest.raises(ValueError, match="mu"):
        closure_holds([D(10), D(60)], FORCE)


def test_flattened_finger_capture_is_neither_form_nor_force_closed():
    """The issue's example (phi1 30, phi2 5, k1/k2 0.1, r/l 0.9, xc 0.96): contacts at beta 0.1 and
    5.0 deg, within 5 deg of the object's bottom. With their mirror, every normal is within 5 deg
    of +y and every friction cone (half-angle atan 2 = 63.4 deg) stays above the horizontal: nothing
    pulls the object down, at mu = 2 or at any mu below cot(5 deg) = 11.4."""
    betas = [D(0.1), D(5.0)]
    points, normals = mirrored_contacts(betas)
    assert not form_closed(points, normals, (0.0, 0.0), 1.0)
    assert not force_closed(points, normals, (0.0, 0.0), 1.0, 2.0)
    assert not closure_holds(betas, FORCE, mu=2.0) and not closure_holds(betas, EQUATOR)
    assert closure_holds(betas, TWO_POINT)  # the default reading calls it a success
    assert not closure_holds(betas, FORCE, mu=11.0) and closure_holds(betas, FORCE, mu=11.6)


def test_equator_is_form_closure_of_the_mirrored_contacts():
    """Independent path: the equator reading and the frictionless LP on the four contacts agree."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        b = rng.uniform(-80.0, 250.0, size=2)
        if np.min(np.abs(b - 90.0)) < 1e-6:
            continue
        points, normals = mirrored_contacts([D(x) for x in b])
        assert form_closed(points, normals, (0.0, 0.0), 1.0).closed is closure_holds([D(x) for x in b], EQUATOR), b


def test_force_reading_is_a_contact_within_atan_mu_of_the_equator():
    """Closed form of the force reading for mu > 0: the four contacts straddle the equator (any
    friction then adds the torque form closure lacks), or one contact lies within atan(mu) of it
    (that contact and its mirror are a pinch inside both cones, Nguyen's test). At mu = 2 this is
    beta_min = 26.57 deg for contacts below the equator."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        b = np.radians(rng.uniform(-80.0, 250.0, size=2))
        mu = float(rng.uniform(0.05, 3.0))
        height = np.arcsin(np.abs(np.cos(b)))  # each contact's angle from the equator [rad]
        straddle = np.min(np.cos(b)) < 0.0 < np.max(np.cos(b))
        if np.min(np.abs(height - math.atan(mu))) < 1e-6:
            continue
        assert closure_holds(list(b), FORCE, mu=mu) is bool(straddle or np.min(height) < math.atan(mu)), (b, mu)
    assert closure_holds([D(10.0), D(26.0)], FORCE, mu=2.0) is False
    assert closure_holds([D(10.0), D(27.0)], FORCE, mu=2.0) is True
    assert not closure_holds([D(30.0), D(100.0)], FORCE, mu=0.0)  # frictionless: no torque, never force-closed


def _finger(finger, ending, betas_deg):
    contacts = tuple(ContactPoint(ContactSite.LINK2, 0.0, 0.0, D(b)) for b in betas_deg)
    return FingerResult(finger, ending, ContactSite.LINK2, 1.0, 0.5, -0.1, -0.2, contacts)


def test_trials_read_force_at_their_own_scenario_mu():
    right = _finger(Finger.RIGHT, Ending.TWO_POINT, (10.0, 40.0))  # needs mu > cot(40 deg) = 1.19
    left = _finger(Finger.LEFT, Ending.DEFLECTION_LIMIT, ())
    obj = GraspObject(0.9, 0.5)
    for mu, expected in ((2.0, "success"), (1.0, "incomplete_closure")):
        trial = TrialResult("fake", None, obj, Scenario(mu=mu), right, left)
        for fingers in FingersOption:
            assert trial.outcome_under(FORCE, fingers)[0].value == expected
        assert trial.outcome_under(TWO_POINT)[0].value == "success"
