"""The analytic close (problem.md section 8.7): range ends, statics at rest, mirror symmetry, and the engine's close.

The statics are checked with the test's own geometry (joint positions, moments as cross products), not the
kernel's: at rest, the grip torque G on each joint, the contacts' forces and the stops' torques sum to zero.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from compliant_grasp.analysis.solver.close import close_finger, close_grasp, finger_params
from compliant_grasp.analysis.solver.kernel import close as kc
from compliant_grasp.analysis.store.grasp_packing import grasp_result
from compliant_grasp.analysis.studies.close_compare import ANGLE_AGREE_DEG, compare_closed
from compliant_grasp.models import Finger, FingerDesign, GraspObject, Scenario
from compliant_grasp.models.grasp_mjcf import A1_MAX, FOLD_MIN
from compliant_grasp.models.grasp_theory import rigid_verdict

FIXTURE = Path(__file__).parent / "data" / "engine_closes.json"
MU = 2.0
GRIP = 1.0


def test_a_finger_that_meets_nothing_closes_to_its_range_ends():
    """Object far away: both joints turn until link 1 stands upright and link 2 is folded to FOLD_MIN."""
    for phi1, phi2 in ((25, 45), (10, 25), (0, 90), (60, 0)):
        d = FingerDesign(phi1, phi2, 0.1)
        fc, _ = close_finger(d, 0.5, (20.0, 20.0), MU, GRIP, (0.0, 0.0))
        assert fc.ending == "rest" and fc.contacts == ()
        assert d.phi1 + fc.theta1 == pytest.approx(A1_MAX, abs=1e-9)
        assert d.phi2 + fc.theta2 == pytest.approx(math.pi - FOLD_MIN, abs=1e-9)
        # both stops hold the grip torque
        assert fc.range_force == pytest.approx((-GRIP, -GRIP), abs=1e-9)


def _rest(phi1, phi2, r, centre, start=(0.0, 0.0), mu=MU):
    d = FingerDesign(phi1, phi2, 0.1)
    q = finger_params(d, r, centre, mu, GRIP, Finger.RIGHT)
    out = np.zeros(kc.NO)
    code = kc.close_finger(start[0], start[1], q, out, np.zeros((0, 3)))
    return d, q, out, code


def _residual(d, r, centre, out, mu=MU):
    """G + contact moments + stop torques at joints 1 and 2, from the test's own geometry."""
    th1, th2 = out[kc.O_TH1], out[kc.O_TH2]
    a1, a2 = d.phi1 + th1, d.phi1 + d.phi2 + th1 + th2
    o, j = np.zeros(2), np.array([math.cos(a1), math.sin(a1)])
    t = j + np.array([math.cos(a2), math.sin(a2)])
    c = np.asarray(centre, float)
    res = np.array([GRIP, GRIP])
    cross = lambda u, v: u[0] * v[1] - u[1] * v[0]  # noqa: E731
    for k, (a, b) in ((kc.C_LINK1, (o, j)), (kc.C_LINK2, (j, t))):
        fn, ft = out[kc.O_F + 2 * k], out[kc.O_F + 2 * k + 1]
        if fn == 0.0 and ft == 0.0:
            continue
        s = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        p = a + s * (b - a)
        assert np.linalg.norm(p - c) - r == pytest.approx(0.0, abs=1e-8)  # a loaded contact touches
        n = (p - c) / np.linalg.norm(p - c)
        force = fn * n + ft * np.array([-n[1], n[0]])
        assert fn >= 0.0 and abs(ft) <= mu * fn * (1 + 1e-9)  # inside the friction cone
        res[0] += cross(p - o, force)
        if k == kc.C_LINK2:
            res[1] += cross(p - j, force)
    f = lambda k: out[kc.O_F + 2 * k]  # noqa: E731
    res += [f(kc.C_FACE) - f(kc.C_UPRIGHT), f(kc.C_BACK) - f(kc.C_FOLD)]
    return res


@pytest.mark.parametrize("phi1, phi2, r, centre", [
    (25, 45, 0.9, (0.4, 1.9)),    # link 2 meets it and slides to rest
    (10, 25, 0.5, (1.2, 0.9)),
    (25, 40, 0.9, (0.1, 0.95)),   # just above the face, near the centreline: link 1 stops, link 2 wraps
    (45, 30, 0.3, (0.3, 1.2)),
])
def test_the_closed_state_balances_the_grip_torque_inside_the_friction_cones(phi1, phi2, r, centre):
    d, q, out, code = _rest(phi1, phi2, r, centre)
    assert code == kc.CLOSE_REST
    loaded = [out[kc.O_F + 2 * k] for k in (kc.C_LINK1, kc.C_LINK2)]
    assert max(loaded) > 0.0  # the finger grips the object
    assert np.abs(_residual(d, r, centre, out)).max() < 1e-9


def test_random_closes_all_come_to_rest_in_balance():
    """60 seeded random designs, objects and frictions (mu 0, 0.5, 2), each finger closed from its rest pose:
    every close ends at rest, balanced within 1e-9 with its forces inside their cones."""
    rng = np.random.default_rng(20261221)
    for _ in range(60):
        phi1 = rng.uniform(0, 90)
        phi2 = rng.uniform(0, 90 - phi1)
        r = float(rng.choice([0.1, 0.5, 0.9]))
        centre = (rng.uniform(-1.5, 2.5), r + rng.uniform(0.0, 2.0))
        mu = float(rng.choice([0.0, 0.5, 2.0]))
        d, q, out, code = _rest(phi1, phi2, r, centre, mu=mu)
        assert code == kc.CLOSE_REST, (phi1, phi2, r, centre, mu)
        assert np.abs(_residual(d, r, centre, out, mu)).max() < 1e-9, (phi1, phi2, r, centre, mu)


def test_friction_decides_whether_the_tip_holds_or_slides_off_and_the_finger_closes_on():
    """A tip that meets the object off its centre: at mu = 2 the cone holds it; at mu 0.5 and 0 it slides off (a
    contact lost during the close) and the finger closes on to its range ends."""
    d = FingerDesign(25, 45, 0.1)
    held, _ = close_finger(d, 0.9, (0.4, 1.9), 2.0, GRIP, (0.0, 0.0))
    assert held.ending == "rest" and [c.site for c in held.contacts] == ["tip"] and held.lifts == 0
    for mu in (0.5, 0.0):
        fc, trace = close_finger(d, 0.9, (0.4, 1.9), mu, GRIP, (0.0, 0.0), trace_rows=100000)
        assert fc.ending == "rest" and fc.contacts == () and fc.lifts == 1
        assert d.phi1 + fc.theta1 == pytest.approx(A1_MAX, abs=1e-9)
        # it slid along link 2's contact (constraint C_LINK2) on the way
        assert (trace[:, 2] == kc.C_LINK2).any()


def test_a_mirror_symmetric_grasp_closes_to_mirror_symmetric_angles_and_contacts():
    d = FingerDesign(25, 45, 0.1)
    centre = (0.0, 1.6)
    closed, closes = close_grasp(d, 0.9, centre, MU, GRIP, (-0.2, 0.1), (-0.2, 0.1))
    right, left = closed.fingers
    assert (right.theta1, right.theta2) == (left.theta1, left.theta2)
    pts = {c.finger: c for c in closed.contacts if c.finger is not None and c.site != "link1"}
    a, b = pts[Finger.RIGHT], pts[Finger.LEFT]
    assert a.point == pytest.approx((-b.point[0], b.point[1]), abs=1e-12)
    assert a.normal == pytest.approx((-b.normal[0], b.normal[1]), abs=1e-12)
    assert a.force == pytest.approx(b.force, rel=1e-12)
    # and an asymmetric one: the left finger at -xc is the right finger at xc
    r_side, _ = close_grasp(d, 0.9, (0.3, 1.6), MU, GRIP, (-0.1, 0.0), (0.0, 0.0))
    l_side, _ = close_grasp(d, 0.9, (-0.3, 1.6), MU, GRIP, (0.0, 0.0), (-0.1, 0.0))
    assert (r_side.fingers[0].theta1, r_side.fingers[0].theta2) == (l_side.fingers[1].theta1,
                                                                     l_side.fingers[1].theta2)


def test_a_wrap_past_the_equator_by_both_fingers_is_form_closed():
    """Both fingers from rest on an object just above the face on the centreline: each wraps it."""
    d = FingerDesign(25, 45, 0.1)
    closed, closes = close_grasp(d, 0.9, (0.0, 0.905), MU, GRIP, (-0.3, 0.0), (-0.3, 0.0))
    assert all(c.ending == "rest" for c in closes)
    pts, nrm = closed.points(), closed.normals()
    assert rigid_verdict(pts, nrm, closed.centre, closed.r, MU).value == "form"


def _fixture():
    return json.loads(FIXTURE.read_text())


@pytest.mark.parametrize("entry", _fixture(), ids=lambda e: f"{e['design']['phi1_deg']:g}/{e['design']['phi2_deg']:g}"
                         f" xc {e['object']['xc']:g} {e['test']['finger']}")
def test_the_analytic_close_agrees_with_the_engines_on_stored_grasps(entry):
    """From the engine's start, the closed angles agree within ANGLE_AGREE_DEG, and the contact sites and the
    closure LP's verdict are equal (engine grasp tests of the named designs, tests/data/make_engine_closes.py)."""
    design = FingerDesign(**entry["design"])
    test = grasp_result(entry["test"], design, GraspObject(**entry["object"]), Scenario(**entry["scenario"]))
    starts = {Finger(f): tuple(th) for f, th in entry["starts"].items()}
    c = compare_closed(test, starts, entry["start_beyond"])
    assert c.endings == ("rest", "rest")
    assert c.angle_diff_deg < ANGLE_AGREE_DEG, (c.engine_deg, c.analytic_deg)
    assert c.sites_agree, (c.engine_sites, c.analytic_sites)
    assert c.verdicts_agree, (c.engine_verdict, c.analytic_verdict)


def test_a_tip_at_the_deflection_limit_may_rest_on_the_stop_or_slide_off():
    """25/45 at xc 2.0 (r 0.9, k1/k2 0.1, mu 2): the analytic push ends with joint 1 on its stop and the tip on the
    object. There rest (the stop holding link 1 down) and a slide are both admissible: the close rests and says so;
    started 1e-3 rad off the stop the finger slides off and closes to its range ends, as the engine's does."""
    from compliant_grasp.analysis.solver import run_trial

    d = FingerDesign(25, 45, 0.1)
    right = run_trial(d, GraspObject(0.9, 2.0), Scenario()).right
    assert right.ending.value == "deflection_limit" and abs(d.phi1 + right.theta1) < 1e-9
    centre = (2.0, right.end_yc)
    on_stop, _ = close_finger(d, 0.9, centre, MU, GRIP, (right.theta1, right.theta2))
    assert on_stop.ending == "rest" and [c.site for c in on_stop.contacts] == ["tip"] and on_stop.rest_or_move
    off_stop, _ = close_finger(d, 0.9, centre, MU, GRIP, (right.theta1 + 1e-3, right.theta2))
    assert off_stop.ending == "rest" and off_stop.contacts == ()
    assert d.phi1 + off_stop.theta1 == pytest.approx(A1_MAX, abs=1e-9)
    assert d.phi2 + off_stop.theta2 == pytest.approx(math.pi - FOLD_MIN, abs=1e-9)
