"""The analytic backend's public entry points: trials, both fingers, scans, readings, step size, the CLI."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from compliant_grasp.analysis import cli

from compliant_grasp.analysis.solver import trials as solver
from compliant_grasp.models import (
    EQUATOR, TWO_POINT, ClosureReading, ContactSite, ContactState, Finger, FingerDesign, FingersOption, GraspObject,
    JamRule, Link1Policy, Outcome, ParameterError, Scenario, Status, xc_scan,
)


def test_trial_is_a_frozen_analytic_result(optimum_design, large_object, paper_scenario):
    t = solver.run_trial(optimum_design, large_object, paper_scenario)
    assert t.backend == "analytic" and t.status is Status.OK
    assert t.outcome is Outcome.SUCCESS and t.deciding.finger is Finger.RIGHT
    assert t.right.first_contact is ContactSite.LINK2 and t.left.ending.value == "no_contact"
    assert len(t.right.contacts) == 2 and {c.site for c in t.right.contacts} == {ContactSite.LINK1, ContactSite.LINK2}
    with pytest.raises(AttributeError):
        t.right.travel = 0.0  # frozen
    out = t.to_json()
    assert out["outcome"] == "success" and out["closure"] == "two_point" and len(out["contacts"]) == 2


def test_left_finger_is_the_right_finger_mirrored():
    d = FingerDesign(30, 40, 1.0)
    for xc in (0.05, 0.15, 0.22):
        at = solver.run_trial(d, GraspObject(0.9, xc), Scenario())
        mirrored = solver.run_trial(d, GraspObject(0.9, -xc), Scenario())
        left, right = at.left, mirrored.right
        assert left.ending is right.ending and left.first_contact is right.first_contact
        assert left.finger is Finger.LEFT and len(left.path) > 3
        assert left.first_contact_yc == right.first_contact_yc
        np.testing.assert_array_equal(left.path.th1, right.path.th1)
        np.testing.assert_array_equal(left.path.th2, right.path.th2)
        np.testing.assert_array_equal(left.path.px, -right.path.px)
        np.testing.assert_array_equal(left.path.py, right.path.py)
        for a, b in zip(left.contacts, right.contacts):
            assert (a.site, a.x, a.y, a.beta_rad) == (b.site, -b.x, b.y, b.beta_rad)


def test_object_out_of_reach_is_no_contact():
    d = FingerDesign(25, 45, 0.1)
    reach = math.cos(d.phi1) + math.cos(d.phi1 + d.phi2)
    t = solver.run_trial(d, GraspObject(0.5, reach + 0.5 + 1e-6), Scenario())
    assert t.outcome is Outcome.NO_CONTACT
    assert t.right.ending.value == "no_contact" and t.right.first_contact is ContactSite.NONE
    assert "never touches" in t.right.message
    # on the face before touching: a small object under the base's own reach
    t = solver.run_trial(FingerDesign(40, 30, 1.0), GraspObject(0.1, -0.05), Scenario())
    assert t.right.ending.value == "no_contact" and "face" in t.right.message


def test_readings_only_reclassify_one_solve():
    t = solver.run_trial(FingerDesign(25, 45, 0.1), GraspObject(0.9, 0.4), Scenario())
    betas = [c.beta_deg for c in t.right.contacts]
    assert max(betas) < 90
    assert t.outcome_under(TWO_POINT)[0] is Outcome.SUCCESS
    assert t.outcome_under(EQUATOR)[0] is Outcome.INCOMPLETE_CLOSURE
    threshold = ClosureReading(max(betas) - 1.0)
    assert t.outcome_under(threshold)[0] is Outcome.SUCCESS


def test_actuate_policy_changes_only_link1_first_contacts():
    d = FingerDesign(40, 30, 1.0)
    push = solver.run_trial(d, GraspObject(0.3, 0.05), Scenario())
    act = solver.run_trial(d, GraspObject(0.3, 0.05), Scenario(link1_policy=Link1Policy.ACTUATE))
    assert push.right.first_contact is ContactSite.LINK1
    assert act.right.ending.value == "two_point" and act.right.travel == 0.0
    assert {s.value for s in act.right.path.state} == {"link1_slide", "actuate", "two_point"}
    tip_first = GraspObject(0.9, 0.6)
    a = solver.run_trial(FingerDesign(25, 45, 0.1), tip_first, Scenario())
    b = solver.run_trial(FingerDesign(25, 45, 0.1), tip_first, Scenario(link1_policy=Link1Policy.ACTUATE))
    np.testing.assert_array_equal(a.right.path.th1, b.right.path.th1)


def test_xc_max_scans_from_outside_in():
    d = FingerDesign(25, 45, 0.1)
    m = solver.xc_max(d, 0.9, Scenario())
    xcs = list(xc_scan(d, 0.9))
    assert m.xcs == tuple(xcs[: len(m.xcs)])
    assert m.outcomes[-1] is Outcome.SUCCESS and all(o is not Outcome.SUCCESS for o in m.outcomes[:-1])
    assert m.xc_max == m.xcs[-1] and m.outcome_beyond is m.outcomes[-2]
    trials, (two, equator) = solver.scan_trials(d, 0.9, Scenario(), [(TWO_POINT, "independent"),
                                                                      (EQUATOR, "common_stop")])
    assert two == m
    assert equator.xc_max is None or equator.xc_max <= two.xc_max
    assert len(trials) >= len(m.xcs)


HANDFUL = [(25, 45, 0.1), (10, 25, 1.0), (25, 40, 10.0), (45, 30, 1.0), (5, 70, 0.1), (60, 0, 1.0)]


@pytest.mark.parametrize("phi1, phi2, k", HANDFUL)
def test_halving_the_step_changes_nothing(phi1, phi2, k):
    """Halving the solver steps on a handful of designs: outcomes, and th at two-point within 0.01 deg."""
    d = FingerDesign(phi1, phi2, k)
    coarse, fine = solver.DEFAULT_OPTIONS, solver.DEFAULT_OPTIONS.halved()
    for r in (0.5, 0.9):
        for xc in xc_scan(d, r, 0.05):
            for x in (xc, -xc):
                a = solver.push_right(d, r, x, Scenario(), coarse)
                b = solver.push_right(d, r, x, Scenario(), fine)
                assert a.ending is b.ending, (phi1, phi2, k, r, x, a.message, b.message)
                if a.ending.value == "two_point":
                    assert abs(math.degrees(a.theta1 - b.theta1)) < 0.01
                    assert abs(math.degrees(a.theta2 - b.theta2)) < 0.01


def test_solver_options_are_validated():
    with pytest.raises(ParameterError, match=r"h_max=0.*> 0"):
        solver.SolverOptions(h_max=0.0)
    with pytest.raises(ParameterError, match=r"dth_max_deg=nan"):
        solver.SolverOptions(dth_max_deg=math.nan)
    assert solver.SolverOptions().halved() == solver.SolverOptions(0.005, 0.5)


@st.composite
def trials(draw):
    phi1 = draw(st.floats(0, 90))
    phi2 = draw(st.floats(0, 90 - phi1))
    k = draw(st.floats(0.05, 20))
    r = draw(st.floats(0.02, 1.5))
    xc = draw(st.floats(-2.0, 3.5))
    mu = draw(st.floats(0.0, 3.0))
    policy = draw(st.sampled_from(list(Link1Policy)))
    jam_rule = draw(st.sampled_from(list(JamRule)))
    return FingerDesign(phi1, phi2, k), GraspObject(r, xc), Scenario(mu=mu, link1_policy=policy, jam_rule=jam_rule)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trials())
@example((FingerDesign(85.44976087586707, 0.0, 1.0), GraspObject(1.0, 0.0), Scenario(mu=0.0)))  # error at first contact
def test_random_trials_end_in_one_outcome_without_nan(spec):
    design, obj, scenario = spec
    t = solver.run_trial(design, obj, scenario)
    for f in (t.right, t.left):
        if f.status is Status.ERROR:
            assert f.message  # a clear error, never a silent one
            continue
        assert f.outcome(TWO_POINT) in set(Outcome)
        for name in ("y", "th1", "th2", "fn", "ft"):
            assert np.all(np.isfinite(getattr(f.path, name))), name
        touching = np.array([s is not ContactState.FREE for s in f.path.state], dtype=bool)
        for name in ("px", "py"):  # the contact point, NaN only where a jump left the finger free
            assert np.all(np.isfinite(getattr(f.path, name)[touching])), name
        if scenario.jam_rule is JamRule.STOP:
            assert f.snaps == ()
        for e in f.snaps:
            assert 0.0 <= e.travel <= f.travel
            assert all(math.isfinite(v) for v in (e.th1_before, e.th2_before, e.th1_after, e.th2_after))
            assert e.landed in set(ContactState)
        assert [e.travel for e in f.snaps] == sorted(e.travel for e in f.snaps)
        assert math.isfinite(f.theta1) and math.isfinite(f.theta2) and math.isfinite(f.travel)
        assert all(math.isfinite(c.beta_rad) for c in f.contacts)
        assert (f.ending.value == "two_point") == (len(f.contacts) == 2)
    failed = Status.ERROR in (t.right.status, t.left.status)
    for reading, fingers in ((TWO_POINT, FingersOption.INDEPENDENT), (EQUATOR, FingersOption.COMMON_STOP)):
        outcome = t.outcome_under(reading, fingers)[0]
        # a solver error on either finger makes the trial an error, never an outcome
        assert outcome is None if failed else outcome in set(Outcome)


def test_cli_trial_and_xcmax_json(capsys):
    rc = cli.main(["trial", "--backend", "analytic", "--phi1", "25", "--phi2", "45", "--k-ratio", "0.1",
                   "--r", "0.9", "--xc", "0.4", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["outcome"] == "success" and out["backend"] == "analytic"
    rc = cli.main(["xcmax", "--backend", "analytic", "--phi1", "25", "--phi2", "45", "--k-ratio", "0.1",
                   "--r", "0.9", "--closure", "equator", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["closure"] == "equator" and out["trials"] > 0
