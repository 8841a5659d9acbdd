"""Physics of the analytic solver's recorded pushes, audited with the plain equations of analysis.statics.

Every check is on the paths the compiled kernel records, against equations the
kernel does not use (full torque balance through the Jacobian transpose, the
contact geometry, the friction law, material-point velocities, energy).
"""

import math

import numpy as np
import pytest

from compliant_grasp.analysis.solver import kernel

from compliant_grasp.analysis.solver import trials as solver

from compliant_grasp.analysis.solver import statics
from compliant_grasp.models import ContactState, FingerDesign, Link1Policy, Scenario

CS = ContactState
STICKING = (CS.TIP_STICK, CS.LINK2_ROLL)
FINE = solver.SolverOptions(h_max=1e-4, dth_max_deg=0.05)

# (phi1, phi2, k1/k2, r, xc): one of each first contact and ending, both sides of the finger
CASES = [
    (25, 45, 0.1, 0.9, 0.4),   # link 2 roll, slide, two-point
    (25, 45, 0.1, 0.9, 0.6),   # tip stick, slide, link 2, two-point
    (25, 45, 0.1, 0.9, 0.8),   # deflection limit
    (25, 45, 0.1, 0.9, 1.0),   # tip self-locking: jammed
    (25, 45, 10.0, 0.5, 1.2),  # tip outside, dragged
    (40, 20, 1.0, 0.5, 0.3),
    (60, 30, 1.0, 0.1, 0.4),
    (10, 25, 0.1, 0.9, 0.45),
    (25, 40, 1.0, 0.9, 0.45),
    (5, 60, 10.0, 0.5, 0.7),
    (45, 0, 1.0, 0.3, 1.1),    # straight finger
    (30, 50, 1.0, 0.1, -0.05),  # the left finger's view: object across the centreline
    (10, 25, 10.0, 0.9, 1.34),  # tip stick, slide, then rolling along link 2
    (15, 15, 10.0, 0.1, 1.82),
]
FINE_CASES = [CASES[i] for i in (0, 1, 4, 5, 12, 13)]


def rows(result, xc, r):
    """Per recorded step: (i, state, centre, contact point, force vector); two-point rows take the state before."""
    p = result.path
    for i in range(len(p)):
        state = p.state[i]
        if state is CS.TWO_POINT and i > 0:
            state = p.state[i - 1]
        if state in (CS.ACTUATE, CS.TWO_POINT):
            continue
        centre = np.array([xc, result.first_contact_yc - p.y[i]])
        point = np.array([p.px[i], p.py[i]])
        n, t = statics.contact_frame(point, centre, r)
        yield i, state, centre, point, p.fn[i] * n + p.ft[i] * t


@pytest.fixture(scope="module")
def pushes():
    out = []
    for phi1, phi2, k, r, xc in CASES:
        d = FingerDesign(phi1, phi2, k)
        out.append((d, r, xc, solver.push_right(d, r, xc, Scenario())))
        if out[-1][-1].snaps:  # the same push under jam_rule=stop, which ends jammed where snap jumps
            out.append((d, r, xc, solver.push_right(d, r, xc, Scenario(jam_rule="stop"))))
    return out


def test_cases_cover_every_state_and_ending(pushes):
    states = {s for *_, f in pushes for s in f.path.state}
    endings = {f.ending.value for *_, f in pushes}
    assert {CS.TIP_STICK, CS.TIP_SLIDE, CS.LINK2_ROLL, CS.LINK2_SLIDE, CS.LINK1_SLIDE, CS.TWO_POINT} <= states
    assert {"two_point", "deflection_limit", "jammed"} <= endings


def test_torque_balance_every_step(pushes):
    for d, r, xc, f in pushes:
        for i, state, _, point, force in rows(f, xc, r):
            res = statics.torque_residual(d, f.path.th1[i], f.path.th2[i], point, force, statics.link_of(state))
            scale = max(1.0, float(np.linalg.norm(force)))
            assert np.max(np.abs(res)) < 1e-9 * scale, (d, xc, i, state, res)


def test_contact_geometry_every_step(pushes):
    for d, r, xc, f in pushes:
        for i, state, centre, point, _ in rows(f, xc, r):
            err = statics.geometry_residual(d, f.path.th1[i], f.path.th2[i], point, centre, r, state)
            assert err < 1e-9, (d, xc, i, state, err)


def _reversal_graze(f, i):
    """Whether step i lies within kernel.REVERSAL_PROBE after a slide turned into a stick (a slip reversal).

    There the sticking force only grazes the cone boundary (sticking and
    sliding share their velocity), and the kernel tests the cone at the end of
    that window instead: the force may lie outside by second-order amounts.
    """
    p = f.path
    for j in range(i, 0, -1):
        if p.state[j] != p.state[j - 1]:
            return p.state[j - 1] in (CS.TIP_SLIDE, CS.LINK2_SLIDE) and p.y[i] - p.y[j] <= kernel.REVERSAL_PROBE
    return False


def test_friction_cone_every_step(pushes):
    mu = Scenario().mu
    grazes = 0
    for d, r, xc, f in pushes:
        for i, state, *_ in rows(f, xc, r):
            fn, ft = f.path.fn[i], f.path.ft[i]
            tol = 1e-9 * max(1.0, abs(fn))
            assert fn >= -tol, (d, xc, i, state, fn)
            if state in STICKING:
                if _reversal_graze(f, i):
                    grazes += 1
                    tol = 1e-6 * max(1.0, abs(fn))
                assert abs(ft) <= mu * fn + tol, (d, xc, i, state, fn, ft)
            elif state is CS.LINK1_SLIDE and ft == 0.0:
                continue  # no slip at all (the contact under the centre): friction is not needed
            else:
                assert abs(abs(ft) - mu * fn) <= tol, (d, xc, i, state, fn, ft)
    assert grazes < 20


def _relative_velocity(d, f, i, point):
    """The finger's material point at the contact, relative to the object, by central differences [l per l]."""
    p = f.path
    dy = p.y[i + 1] - p.y[i - 1]
    dth1 = (p.th1[i + 1] - p.th1[i - 1]) / dy
    dth2 = (p.th2[i + 1] - p.th2[i - 1]) / dy
    link = statics.link_of(p.state[i])
    v = statics.material_velocity(d, p.th1[i], p.th2[i], dth1, dth2, point, link)
    return v - np.array([0.0, -1.0])


@pytest.fixture(scope="module")
def fine_pushes():
    out = []
    for phi1, phi2, k, r, xc in FINE_CASES:
        d = FingerDesign(phi1, phi2, k)
        out.append((d, r, xc, solver.push_right(d, r, xc, Scenario(), FINE)))
    return out


def _interior(f, i):
    p = f.path
    return 0 < i < len(p) - 1 and p.state[i - 1] == p.state[i] == p.state[i + 1] and p.y[i + 1] - p.y[i - 1] > 1e-6


def test_rolling_link_moves_with_the_object(fine_pushes):
    checked = 0
    for d, r, xc, f in fine_pushes:
        for i, state, _, point, _ in rows(f, xc, r):
            if state is CS.LINK2_ROLL and _interior(f, i):
                v = _relative_velocity(d, f, i, point)
                assert np.linalg.norm(v) < 1e-4, (d, xc, i, v)
                checked += 1
    assert checked > 20


def test_sliding_friction_opposes_the_slip(fine_pushes):
    checked = 0
    for d, r, xc, f in fine_pushes:
        for i, state, centre, point, _ in rows(f, xc, r):
            if state in (CS.TIP_SLIDE, CS.LINK2_SLIDE, CS.LINK1_SLIDE) and _interior(f, i):
                _, t = statics.contact_frame(point, centre, r)
                slip = float(np.dot(_relative_velocity(d, f, i, point), t))
                if abs(slip) > 1e-3:
                    assert slip * f.path.ft[i] < 0, (d, xc, i, state, slip, f.path.ft[i])
                    checked += 1
    assert checked > 20


def test_sticking_tip_stays_on_one_material_point():
    d = FingerDesign(25, 45, 0.1)
    f = solver.push_right(d, 0.9, 1.0, Scenario())
    p = f.path
    # each stick holds one point from where it starts to where it ends; a jump (two steps at one
    # travel) lands on a new point
    runs, run = [], []
    for i in range(len(p)):
        if p.state[i] is CS.TIP_STICK and not (run and p.y[i] == p.y[i - 1]):
            run.append((p.px[i] - 1.0, p.py[i] - (f.first_contact_yc - p.y[i])))
        else:
            runs.append(run)
            run = [(p.px[i] - 1.0, p.py[i] - (f.first_contact_yc - p.y[i]))] if p.state[i] is CS.TIP_STICK else []
    runs.append(run)
    assert max(len(r) for r in runs) > 10
    for offsets in runs:
        if offsets:
            np.testing.assert_allclose(offsets, [offsets[0]] * len(offsets), atol=1e-12)


@pytest.mark.parametrize("phi1, phi2, k, r, xc", [(25, 45, 0.1, 0.9, 0.6), (40, 20, 1.0, 0.5, 0.3),
                                                   (10, 60, 10.0, 0.5, 0.9), (25, 45, 1.0, 0.9, 0.4)])
def test_frictionless_work_equals_spring_energy(phi1, phi2, k, r, xc):
    """With mu = 0 the force is normal, so its work on the finger is the work against the object's motion."""
    d = FingerDesign(phi1, phi2, k)
    f = solver.push_right(d, r, xc, Scenario(mu=0.0), solver.SolverOptions(h_max=1e-3, dth_max_deg=0.1))
    p = f.path
    assert f.travel > 0.05
    power = []
    for i, _, centre, point, force in rows(f, xc, r):
        power.append(-force[1])  # F . v_object with v_object = (0, -1): the normal force does no work tangentially
    work = np.trapezoid(power, p.y[: len(power)])
    gained = statics.spring_energy(d, p.th1[len(power) - 1], p.th2[len(power) - 1])
    assert work == pytest.approx(gained, rel=1e-4)


def test_scaling_both_stiffnesses_scales_forces_only():
    base = FingerDesign(25, 45, 0.1)
    stiff = FingerDesign(25, 45, 0.1, k2=7.0)
    a = solver.push_right(base, 0.9, 0.6, Scenario())
    b = solver.push_right(stiff, 0.9, 0.6, Scenario())
    for name in ("y", "th1", "th2", "px", "py"):
        np.testing.assert_array_equal(getattr(a.path, name), getattr(b.path, name))
    # forces are per unit k2: the absolute force is k2 times the recorded one and balances the stiffer springs
    for i, state, _, point, force in rows(b, 0.6, 0.9):
        res = statics.torque_residual(stiff, b.path.th1[i], b.path.th2[i], point, force, statics.link_of(state))
        absolute = stiff.k2 * res  # k1 = k_ratio k2 and k2 both scaled: residual scales by k2
        assert np.max(np.abs(absolute)) < 1e-9 * stiff.k2 * max(1.0, float(np.linalg.norm(force)))


def test_link1_contact_matches_closed_form():
    d = FingerDesign(40, 30, 1.0)
    r, xc = 0.3, 0.05
    f = solver.push_right(d, r, xc, Scenario())
    assert f.first_contact.value == "link1"
    p = f.path
    link1 = [i for i in range(len(p)) if p.state[i] is CS.LINK1_SLIDE]
    assert len(link1) > 10
    for i in link1:
        th1, th2, s1, fn = statics.link1_closed_form(d, r, xc, f.first_contact_yc - p.y[i])
        assert p.th2[i] == 0.0
        assert p.th1[i] == pytest.approx(th1, abs=1e-12)
        assert p.fn[i] == pytest.approx(fn, rel=1e-12, abs=1e-12)
        assert math.hypot(p.px[i], p.py[i]) == pytest.approx(s1, abs=1e-12)


def test_straight_finger_tip_contact_bends_the_knee_outward():
    """phi2 = 0: the tip's inverse kinematics is singular at rest; problem.md section 2.5 takes the knee-outward branch."""
    d = FingerDesign(45, 0, 1.0)
    f = solver.push_right(d, 0.3, 1.6, Scenario())
    assert f.first_contact.value == "tip"
    p = f.path
    assert len(p) > 3 and "phi2=0" in f.message
    for i in range(1, len(p)):
        j, tip, _, _ = statics.joints(d, p.th1[i], p.th2[i])
        assert statics.cross(tip, j) <= 1e-15  # the knee on the outer (clockwise) side of the chord base-tip
    assert p.th2[1] > 0


def test_straight_finger_link_contact_keeps_joint2_unloaded():
    d = FingerDesign(45, 0, 1.0)
    f = solver.push_right(d, 0.3, 0.2, Scenario())
    assert f.first_contact.value == "link1"
    assert all(th2 == 0.0 for th2, s in zip(f.path.th2, f.path.state) if s is CS.LINK1_SLIDE)


def test_actuate_closes_link2_onto_the_object():
    d = FingerDesign(40, 30, 1.0)
    f = solver.push_right(d, 0.3, 0.05, Scenario(link1_policy=Link1Policy.ACTUATE))
    assert f.ending.value == "two_point" and f.travel == 0.0 and f.theta1 == 0.0 and f.theta2 > 0
    centre = np.array([0.05, f.first_contact_yc])
    second = f.contacts[1]
    assert abs(math.hypot(second.x - centre[0], second.y - centre[1]) - 0.3) < 1e-12
    j, tip, _, a2 = statics.joints(d, 0.0, f.theta2)
    # link 2 (its final angle) is tangent there, or its tip touches
    if second.site.value == "link2":
        assert second.beta_rad == pytest.approx(a2, abs=1e-12)
    else:
        np.testing.assert_allclose([second.x, second.y], tip, atol=1e-12)
