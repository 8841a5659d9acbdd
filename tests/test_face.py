"""The object pressed into the face through a contact at the base joint (problem.md section 4): the rule and both backends."""

import math

import mujoco
import numpy as np
import pytest

from compliant_grasp import sim
from compliant_grasp.analysis.solver import run_trial
from compliant_grasp.models import (
    BASE_LEVER_MAX, FACE_GAP_MAX, ContactSite, EngineOptions, Ending, FingerDesign, GraspObject, Scenario,
    pressed_into_face,
)
from compliant_grasp.models.face import lever_of
from compliant_grasp.sim.contacts import classify
from compliant_grasp.sim.model import finger_model, layout

ENGINE = EngineOptions()
DEPTH = 1e-4  # placed penetration [l]


def _placed_on_link1(design, r, a1):
    """The engine's classification of an object at the centreline (xc = 0) tangent to link 1 at angle a1 [rad].

    th2 = 0 (a link-1 contact has no moment about joint 2). The circle centred on the
    y axis touches the line at angle a1 through the base joint at lever r tan a1, its
    centre at height r / cos a1. Returns (contacts, centre).
    """
    model = finger_model(design, r, Scenario(), ENGINE)
    lay = layout(model)
    data = mujoco.MjData(model)
    data.qpos[lay.j1_q], data.qpos[lay.j2_q] = a1 - design.phi1, 0.0
    centre = np.array([0.0, (r - DEPTH) / math.cos(a1)])
    data.mocap_pos[0] = [centre[0], centre[1], 0.0]
    mujoco.mj_forward(model, data)
    c = classify(data.sensordata[None], data.qpos[None], lay, np.array([design.phi1]), np.array([design.phi2]),
                 np.array([centre]), np.array([r]), np.array([design.k2]))
    return c, centre


@pytest.mark.parametrize("r", [0.1, 0.5, 0.9])
def test_object_at_the_centreline_pressed_onto_both_bases(r):
    """Placed geometry: the object on the y axis touches each finger's link 1 next to the base joint.

    By symmetry the left finger sees the right finger's picture (xc = -0 = 0): the
    engine's own contact data (which link, the contact point, the object's height)
    satisfies the rule as the finger is pressed down towards the face (lever
    shrinking), and not when it moves back up, or far from the face, or far out on link 1.
    """
    design = FingerDesign(30, 40, 1.0)
    levers, gaps = [], []
    for a1 in np.radians([20.0, 10.0, 5.0]):  # pressed down: a1 falls towards the face
        c, centre = _placed_on_link1(design, r, a1)
        assert c.touch1[0] and not c.touch2[0]
        lever = lever_of(*c.p1[0])
        assert lever == pytest.approx(r * math.tan(a1), abs=1e-3)
        levers.append(lever)
        gaps.append(centre[1] - r)
    for before, now, gap in zip(levers, levers[1:], gaps[1:]):
        assert now <= BASE_LEVER_MAX and gap <= FACE_GAP_MAX
        assert pressed_into_face(True, now, before, gap)
        assert not pressed_into_face(True, before, now, gap)  # the contact moving away from the base joint
        assert not pressed_into_face(False, now, before, gap)  # link 2 touching too: not this event
        assert not pressed_into_face(True, now, math.nan, gap)  # no earlier point: no trend
    # the torque balance's force k1 |th1| / s grows as the contact runs into the joint
    forces = [design.k1 * (design.phi1 - a1) / s for a1, s in zip(np.radians([20.0, 10.0, 5.0]), levers)]
    assert forces[0] < forces[1] < forces[2]


def test_far_from_the_base_or_the_face_is_not_the_event():
    """A contact out on link 1, or an object high above the face, is not pressed into it."""
    assert not pressed_into_face(True, BASE_LEVER_MAX + 0.01, 0.5, 0.01)
    assert not pressed_into_face(True, 0.1, 0.2, FACE_GAP_MAX + 0.01)


def test_centreline_gap_bound_holds_for_the_grid_radii():
    """For an object on the centreline, a lever s <= BASE_LEVER_MAX puts it within FACE_GAP_MAX of the face."""
    for r in (0.1, 0.5, 0.9):
        s = BASE_LEVER_MAX
        assert r * (math.sqrt(1 + (s / r) ** 2) - 1) < FACE_GAP_MAX


@pytest.mark.parametrize("case", [(15, 45, 10.0, 0.9, 0.0), (75, 15, 10.0, 0.1, 0.1), (45, 45, 10.0, 0.5, 0.1)])
def test_push_into_the_face_at_the_base_is_the_deflection_limit_in_both_backends(case):
    """A real push: the analytic object reaches the face; the engine's bounded drive stops just short of it.

    Both end deflection_limit on link 1, the engine with the message that says why,
    its contact within BASE_LEVER_MAX of the base joint and the object within
    FACE_GAP_MAX of the face; the analytic push's last contact lies on the face
    at the object's lowest point (x = xc), the lever the contact runs into.
    """
    p1, p2, k, r, xc = case
    design, obj = FingerDesign(p1, p2, k), GraspObject(r, xc)
    analytic = run_trial(design, obj, Scenario()).right
    engine = sim.run_trial(design, obj, Scenario(), options=ENGINE).right
    assert analytic.ending is Ending.DEFLECTION_LIMIT and "reached the robot face" in analytic.message
    assert [c.site for c in analytic.contacts] == [ContactSite.LINK1]
    # the gap closes to 1e-9 l; at xc = 0 the lever there is sqrt(2 r gap), a few 1e-5 l
    assert abs(analytic.end_yc - r) < 1e-9 and analytic.contacts[0].x == pytest.approx(xc, abs=1e-4)
    assert engine.ending is Ending.DEFLECTION_LIMIT, engine.message
    assert "runs into the base joint" in engine.message and "just short of the robot face" in engine.message
    assert [c.site for c in engine.contacts] == [ContactSite.LINK1]
    (c,) = engine.contacts
    assert lever_of(c.x, c.y) <= BASE_LEVER_MAX
    assert 0.0 < engine.end_yc - r <= FACE_GAP_MAX
    # the engine stopped short of the face: joint 1 has not turned as far as the analytic push's
    assert abs(engine.theta1) < abs(analytic.theta1)
