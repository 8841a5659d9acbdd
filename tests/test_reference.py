"""The compiled kernel against the plain reference push (full residuals, scipy, fixed steps) on a sample."""

import math

import pytest

from compliant_grasp.analysis.solver import reference

from compliant_grasp.analysis.solver import trials as solver
from compliant_grasp.models import FingerDesign, Scenario

SAMPLE = [
    (25, 45, 0.1, 0.9, 0.4),   # link 2 roll, slide, two-point
    (25, 45, 0.1, 0.9, 0.6),   # tip stick, slide, link 2 slide, two-point
    (25, 45, 0.1, 0.9, 0.8),   # deflection limit
    (25, 45, 0.1, 0.9, 1.0),   # self-locking tip: jammed
    (25, 45, 10.0, 0.5, 1.2),  # tip outside, dragged to the face
    (10, 25, 10.0, 0.9, 1.34),  # slide back into rolling
    (40, 30, 1.0, 0.3, 0.05),  # link 1
    (5, 60, 10.0, 0.5, 0.7),
    (25, 40, 1.0, 0.9, 0.45),
    (60, 30, 1.0, 0.1, 0.4),
]


@pytest.mark.parametrize("phi1, phi2, k, r, xc", SAMPLE)
def test_kernel_matches_reference(phi1, phi2, k, r, xc):
    d = FingerDesign(phi1, phi2, k)
    # the reference reads a loss of equilibrium as jam_rule 'stop'; the jump is tested in test_jump.py
    ref = reference.reference_push(d, r, xc, Scenario(jam_rule="stop"))
    fast = solver.push_right(d, r, xc, Scenario(jam_rule="stop"))
    assert fast.ending.value == ref.ending
    assert list(dict.fromkeys(s for s in fast.path.state if s.value != "two_point")) == list(dict.fromkeys(ref.states))
    assert fast.travel == pytest.approx(ref.travel, abs=1e-6)
    assert abs(math.degrees(fast.theta1 - ref.theta1)) < 1e-5
    assert abs(math.degrees(fast.theta2 - ref.theta2)) < 1e-5
