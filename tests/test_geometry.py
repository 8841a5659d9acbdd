"""Finger kinematics and contact angles against problem.md section 1."""

import math

import numpy as np
from numpy.testing import assert_allclose

from compliant_grasp.models import FingerDesign, contact_beta, mirror_x, right_finger_points


def test_rest_pose_formula():
    d = FingerDesign(25, 45)
    j, t = right_finger_points(d)
    a1, a2 = math.radians(25), math.radians(70)
    assert_allclose(j, [math.cos(a1), math.sin(a1)], atol=1e-15)
    assert_allclose(t, [math.cos(a1) + math.cos(a2), math.sin(a1) + math.sin(a2)], atol=1e-15)


def test_deflections_vectorise_and_mirror():
    d = FingerDesign(10, 30)
    th1 = np.array([0.0, -0.1, 0.2])
    th2 = np.array([0.1, 0.0, -0.3])
    j, t = right_finger_points(d, th1, th2)
    assert j.shape == t.shape == (3, 2)
    assert_allclose(np.linalg.norm(j, axis=1), 1.0, atol=1e-15)
    assert_allclose(np.linalg.norm(t - j, axis=1), 1.0, atol=1e-15)
    assert_allclose(mirror_x(mirror_x(t)), t, atol=0)


def test_beta_of_link_contact_equals_link_angle():
    rng = np.random.default_rng(0)
    for a in rng.uniform(0, math.pi, 20):
        centre = np.array([0.3, 1.2])
        r = 0.7
        point = centre + r * np.array([math.sin(a), -math.cos(a)])  # where a line at angle a touches
        assert math.isclose(contact_beta(point, centre), a, abs_tol=1e-12)
