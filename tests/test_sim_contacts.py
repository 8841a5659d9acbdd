"""Contact classification on placed geometry: labels, contact points and beta angles."""

import math

import mujoco
import numpy as np
import pytest

from compliant_grasp.models import EngineOptions, FingerDesign, Scenario
from compliant_grasp.models.geometry import contact_beta, right_finger_points
from compliant_grasp.sim.contacts import classify
from compliant_grasp.sim.model import finger_model, layout

ENGINE = EngineOptions()
DEPTH = 1e-4  # placed penetration [l]


def _classify(design, r, th, centre, sensordata=None):
    """Classify one placed configuration; sensordata, if a list, receives the raw sensor values."""
    model = finger_model(design, r, Scenario(), ENGINE)
    lay = layout(model)
    data = mujoco.MjData(model)
    data.qpos[lay.j1_q], data.qpos[lay.j2_q] = th
    data.mocap_pos[0] = [centre[0], centre[1], 0.0]
    mujoco.mj_forward(model, data)
    if sensordata is not None:
        sensordata.append((data.sensordata.copy(), lay))
    return classify(data.sensordata[None], data.qpos[None], lay, np.array([design.phi1]), np.array([design.phi2]),
                    np.array([centre]), np.array([r]), np.array([design.k2]))


def _normal(a):
    return np.array([-math.sin(a), math.cos(a)])


DESIGN = FingerDesign(30, 40, 1.0)
TH = (-0.1, 0.2)


def test_object_on_link1():
    a1 = DESIGN.phi1 + TH[0]
    r = 0.1
    centre = 0.5 * np.array([math.cos(a1), math.sin(a1)]) + (r - DEPTH) * _normal(a1)
    c = _classify(DESIGN, r, TH, centre)
    assert c.touch1[0] and not c.touch2[0]
    assert c.beta1[0] == pytest.approx(a1, abs=1e-6)
    np.testing.assert_allclose(c.p1[0], 0.5 * np.array([math.cos(a1), math.sin(a1)]), atol=2 * DEPTH)


def test_object_on_link2_side():
    joint2, _ = right_finger_points(DESIGN, *TH)
    a2 = DESIGN.phi1 + DESIGN.phi2 + sum(TH)
    r = 0.1
    centre = joint2 + 0.5 * np.array([math.cos(a2), math.sin(a2)]) + (r - DEPTH) * _normal(a2)
    c = _classify(DESIGN, r, TH, centre)
    assert c.touch2[0] and not c.touch1[0] and not c.tip[0]
    assert c.beta2[0] == pytest.approx(a2, abs=1e-6)


def test_object_on_the_tip():
    _, tip = right_finger_points(DESIGN, *TH)
    a2 = DESIGN.phi1 + DESIGN.phi2 + sum(TH)
    r = 0.1
    direction = np.array([math.cos(a2), math.sin(a2)]) + _normal(a2)
    direction /= np.linalg.norm(direction)
    centre = tip + (r - DEPTH) * direction
    c = _classify(DESIGN, r, TH, centre)
    assert c.touch2[0] and c.tip[0] and not c.touch1[0]
    np.testing.assert_allclose(c.p2[0], tip, atol=2 * DEPTH)
    assert c.beta2[0] == pytest.approx(contact_beta(tip, centre), abs=1e-3)


def test_object_in_the_knee_touches_both_links():
    """A circle tangent to both links (the inner side of the knee) is a two-point contact with betas a1, a2."""
    joint2, _ = right_finger_points(DESIGN, *TH)
    a1 = DESIGN.phi1 + TH[0]
    a2 = a1 + DESIGN.phi2 + TH[1]
    r = 0.3
    rr = r - DEPTH
    n1, n2 = _normal(a1), _normal(a2)
    centre = np.linalg.solve(np.stack([n1, n2]), [rr, rr + joint2 @ n2])
    c = _classify(DESIGN, r, TH, centre)
    assert c.touch1[0] and c.touch2[0] and not c.tip[0]
    assert c.beta1[0] == pytest.approx(a1, abs=1e-6)
    assert c.beta2[0] == pytest.approx(a2, abs=1e-6)
    assert c.pen[0] == pytest.approx(DEPTH, abs=1e-9)


@pytest.mark.parametrize("th2", [0.0, -0.2])
def test_object_on_a_convex_knee_is_one_link1_contact(th2):
    """A straight finger (or one bent outward) touched at the knee: both capsules' caps report the same point.

    That is one contact of the line model, counted once on link 1 with both
    caps' force, never a two-point contact.
    """
    straight = FingerDesign(30, 0, 1.0)
    th = (0.0, th2)
    joint2, _ = right_finger_points(straight, *th)
    a1 = straight.phi1 + th[0]
    a2 = a1 + th2
    bisector = _normal(a1) + _normal(a2)
    centre = joint2 + (0.2 - DEPTH) * bisector / np.linalg.norm(bisector)
    raw = []
    c = _classify(straight, 0.2, th, centre, raw)
    (sd, lay), = raw
    assert sd[lay.link1] > 0 and sd[lay.link2] > 0  # both capsules report the contact
    assert c.touch1[0] and c.pressed1[0] and not c.touch2[0] and not c.pressed2[0]
    np.testing.assert_allclose(c.p1[0], joint2, atol=2 * DEPTH)
    assert np.isnan(c.p2[0]).all() and c.fn2[0] == 0.0
    assert c.beta1[0] == pytest.approx(contact_beta(joint2, centre), abs=1e-3)
    # the one contact carries both caps' normal force (the solver may put it on either cap)
    assert sd[lay.link1 + 1] + sd[lay.link2 + 1] > 0
    assert c.fn1[0] == pytest.approx((sd[lay.link1 + 1] + sd[lay.link2 + 1]) / straight.k2, rel=1e-12)


def test_knee_cap_in_the_band_beside_a_side_contact_is_not_a_second_contact():
    """A hair-concave knee (th2 = +1e-4 rad, so not convex): the object pressed on link 2's side just past
    the knee has link 1's end cap inside the touch band. A circle touching link 2 there cannot also touch
    the knee, so that is one contact, on link 2, not a two-point contact."""
    straight = FingerDesign(30, 0, 1.0)
    th = (0.0, 1e-4)
    joint2, _ = right_finger_points(straight, *th)
    a2 = straight.phi1 + th[1]
    r = 0.2
    centre = joint2 + 0.0135 * np.array([math.cos(a2), math.sin(a2)]) + (r - DEPTH) * _normal(a2)
    raw = []
    c = _classify(straight, r, th, centre, raw)
    (sd, lay), = raw
    assert sd[lay.link1] > 0 and sd[lay.link1 + 4] > 0  # link 1's cap is reported, inside the band, not pressed
    assert c.touch2[0] and c.pressed2[0] and not c.touch1[0] and not c.tip[0]
    assert c.beta2[0] == pytest.approx(a2, abs=1e-6)


def test_object_just_beside_a_straight_knee_stays_on_one_link():
    """Away from the knee (more than the tip tolerance along link 2) the contact is link 2's own."""
    straight = FingerDesign(30, 0, 1.0)
    joint2, _ = right_finger_points(straight, 0.0, 0.0)
    a = straight.phi1
    centre = joint2 + 0.05 * np.array([math.cos(a), math.sin(a)]) + (0.2 - DEPTH) * _normal(a)
    c = _classify(straight, 0.2, (0.0, 0.0), centre)
    assert c.touch2[0] and not c.touch1[0] and not c.tip[0]
    assert c.beta2[0] == pytest.approx(a, abs=1e-6)


def test_far_object_touches_nothing():
    c = _classify(DESIGN, 0.1, TH, np.array([0.0, 3.0]))
    assert not (c.touch1[0] or c.touch2[0] or c.face[0])
    assert np.isnan(c.p1[0]).all() and c.pen[0] == 0.0
