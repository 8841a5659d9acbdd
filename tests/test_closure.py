"""The one closure test (problem.md section 3) and its named readings."""

import math

import pytest

from compliant_grasp.models import EQUATOR, TWO_POINT, ClosureReading, ParameterError, closure_holds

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
    for text in ("two_point", "equator", "beta_min=30", "beta_min=12.5"):
        assert ClosureReading.parse(text).name == text
    assert ClosureReading.parse("beta_min=90") == EQUATOR


@pytest.mark.parametrize("text", ["beta_min=95", "beta_min=-1", "beta_min=abc", "half", "beta_min=nan"])
def test_bad_readings_rejected(text):
    with pytest.raises(ParameterError, match="closure|beta_min"):
        ClosureReading.parse(text)


def test_closure_needs_two_contacts():
    with pytest.raises(ValueError, match="two-point"):
        closure_holds([D(100)], EQUATOR)
