"""Contact angles are never wrapped (problem.md section 3), and phi1 = 0 touching only at the face is no_contact
(problem.md section 2.5), in both backends alike."""

import math

import pytest
from hypothesis import given, strategies as st

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.models import (
    EQUATOR, ContactPoint, ContactSite, Ending, FingerDesign, GraspObject, Outcome, Scenario, closure_holds,
)
from compliant_grasp.models.geometry import unwrap_beta

BACKENDS = (solver, sim)


@given(st.floats(-20.0, 20.0, allow_nan=False))
def test_unwrap_keeps_the_angle_and_lands_in_the_right_fingers_window(beta):
    b = unwrap_beta(beta)
    assert -0.5 * math.pi <= b < 1.5 * math.pi
    assert math.cos(b) == pytest.approx(math.cos(beta), abs=1e-9)
    assert math.sin(b) == pytest.approx(math.sin(beta), abs=1e-9)


def test_an_angle_in_the_window_is_kept_to_the_last_bit():
    for deg in (-90.0, -45.0, 0.0, 15.0, 89.9, 195.8, 269.9):
        assert unwrap_beta(math.radians(deg)) == math.radians(deg)


def test_a_link_driven_past_vertical_keeps_its_angle():
    """A link at 195.8 deg touches at beta = 195.8 deg, not -164.2: with a contact at 30 deg the mirrored four
    contacts lie in no half circle."""
    c = ContactPoint(ContactSite.LINK2, 0.0, 0.0, math.radians(-164.2))
    assert c.beta_deg == pytest.approx(195.8)
    assert closure_holds([math.radians(30.0), c.beta_rad], EQUATOR)


@pytest.mark.parametrize("backend", BACKENDS, ids=lambda b: b.BACKEND)
def test_actuated_link2_past_vertical_closes_under_the_equator_reading(backend):
    t = backend.run_trial(FingerDesign(30, 30, 1.0), GraspObject(0.1, 0.12), Scenario(link1_policy="actuate"),
                          reading=EQUATOR)
    betas = sorted(c.beta_deg for c in t.deciding.contacts)
    assert t.outcome is Outcome.SUCCESS, betas
    assert betas[0] < 90.0 < 180.0 < betas[-1] < 270.0


@pytest.mark.parametrize("backend", BACKENDS, ids=lambda b: b.BACKEND)
@pytest.mark.parametrize("xc", [0.3, 0.6])
def test_phi1_zero_touching_only_at_the_face_is_no_contact(backend, xc):
    t = backend.run_trial(FingerDesign(0, 45, 1.0), GraspObject(0.5, xc), Scenario())
    assert t.right.ending is Ending.NO_CONTACT and t.right.travel == 0.0 and (t.right.theta1, t.right.theta2) == (0, 0)
    assert t.outcome is Outcome.NO_CONTACT
