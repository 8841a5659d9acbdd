"""The push-on stopping rule (problem.md section 8.1): a capture pushed on to the deflection limit, its rows keyed
apart from push_end's, a resumed study that simulates nothing, and the held workspace it gives."""

import io
import math
from dataclasses import replace

import numpy as np
import pytest

from compliant_grasp import sim
from compliant_grasp.analysis.evaluation.held import (
    PUSH_ON_RULE, HeldCriterion, held_outcome, load_held_scans, views_of,
)
from compliant_grasp.analysis.runs import grasp_runner
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspRow, GraspTable
from compliant_grasp.analysis.studies.grasp_study import run_grasp_study
from compliant_grasp.models import (
    TWO_POINT, ContactSite, Ending, Finger, FingerDesign, FingersOption, GraspObject, Outcome, Scenario, Status,
    SweepGrid,
)
from compliant_grasp.sim import detect, grasp, grasp_pushon

from fake_backend import fake_trial
from fake_grasp import _fake_test

OPTIMUM = FingerDesign(25.0, 45.0, 0.1)  # the paper's optimum, at r/l 0.9


def test_a_capture_pushed_on_passes_the_capture_where_the_push_stopped_and_ends_at_the_deflection_limit():
    spec = (OPTIMUM, GraspObject(0.9, 0.3), Scenario())
    (trial,) = [t for g in sim.run_trials([spec]) for t in g]
    assert trial.right.ending is Ending.TWO_POINT  # the push captures
    (on,) = grasp_pushon.push_on([(trial, Finger.RIGHT)], sim.DEFAULT_OPTIONS)
    f = on.result
    assert f.status is Status.OK and f.ending is Ending.DEFLECTION_LIMIT
    assert on.capture_travel == trial.right.travel  # the same path up to the capture, bit for bit
    assert f.travel > on.capture_travel + 0.05  # pushed on well beyond it
    a1 = OPTIMUM.phi1 + f.theta1
    assert a1 <= sim.DEFAULT_OPTIONS.limit_tol  # link 1 on the robot face
    assert f.first_contact_yc == trial.right.first_contact_yc and f.end_yc < trial.right.end_yc


def test_the_vectorless_outer_side_test_is_the_drivers():
    rng = np.random.default_rng(3)
    for _ in range(500):
        t1, t2, tip = (bool(v) for v in rng.integers(0, 2, 3))
        b1, b2, a1, a2 = rng.uniform(-4, 4, 4)
        assert grasp_pushon._passed_outside(t1, t2, tip, b1, b2, a1, a2) == detect._passed_outside(
            t1, t2, tip, b1, b2, a1, a2)


def test_the_push_on_code_is_outside_the_push_end_version_and_inside_its_own():
    here = grasp_pushon.PUSH_ON_SOURCES[-1]
    assert here.name == "grasp_pushon.py" and here not in grasp.GRASP_SOURCES
    assert set(grasp.GRASP_SOURCES) < set(grasp_pushon.PUSH_ON_SOURCES)
    versions = grasp_runner.rule_versions()
    assert versions["push_end"] == sim.grasp_code_version() != versions[PUSH_ON_RULE]


def _fake_engine(monkeypatch, calls):
    """The engine runner's three engine calls stood in for by the fakes: the push (fake_trial), the push_end test
    and the push on (a capture pushed on to the deflection limit, 0.2 l further)."""

    def run_trials(specs, options=None, stats=None):
        calls["push"] += len(specs)
        yield [fake_trial(*s, backend="engine") for s in specs]

    def grasp_trials(trials, engine=None, options=None, nthread=0):
        for t in trials:
            for f in (t.right, t.left):
                if f.ending in (Ending.TWO_POINT, Ending.DEFLECTION_LIMIT, Ending.JAMMED):
                    calls["push_end"] += 1
                    yield _fake_test(t.design, t.obj, t.scenario, f)

    def push_on_grasp_trials(trials, engine=None, options=None, nthread=0, captured_only=False):
        for t in trials:
            pushed, tests = {}, []
            on = t
            if grasp_pushon.captured(t.right):
                far = replace(t.right, ending=Ending.DEFLECTION_LIMIT, travel=t.right.travel + 0.2)
                pushed[Finger.RIGHT] = grasp_pushon.PushedOn(far, t.right.travel)
                on = replace(t, right=far)
                calls["push_on"] += 1
                tests.append(_fake_test(t.design, t.obj, t.scenario, far, t.right.contacts))
            if not captured_only and on.left.ending is Ending.DEFLECTION_LIMIT:
                calls["push_end"] += 1
                tests.append(_fake_test(t.design, t.obj, t.scenario, on.left))
            yield grasp_pushon.PushOnTrial(on, pushed, tests)

    monkeypatch.setattr(sim, "run_trials", run_trials)
    monkeypatch.setattr(sim, "grasp_trials", grasp_trials)
    monkeypatch.setattr(sim, "push_on_grasp_trials", push_on_grasp_trials)


GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(0.1,), radii=(0.5,), xc_step=0.05)


def test_push_on_rows_are_keyed_apart_reuse_the_push_end_tests_and_a_resumed_study_simulates_nothing(tmp_path,
                                                                                                  monkeypatch):
    calls = {"push": 0, "push_end": 0, "push_on": 0}
    _fake_engine(monkeypatch, calls)
    with ResultStore(tmp_path / "s.sqlite") as store:
        runner = grasp_runner.engine_grasp_runner(store)
        first = run_grasp_study(GRID, store, runner, stream=io.StringIO())
        table = GraspTable(store)
        end, on = table.rows(stop_rule="push_end"), table.rows(stop_rule=PUSH_ON_RULE)
        assert first.errors == 0 and end and on and calls["push_on"] > 0
        assert not {g.key for g in end} & {g.key for g in on}  # the two rules' rows never share a key
        assert {g.version for g in end} == {sim.grasp_code_version()}
        assert {g.version for g in on} == {sim.push_on_code_version()}
        by_xc = {(g.design, g.obj.xc): g for g in end}
        for g in on:
            if not g.record["pushed_on"]:  # no capture: the push_end row under the push-on rule
                twin = by_xc[g.design, g.obj.xc]
                assert (g.verdict, g.strength, g.record["tests"]) == (twin.verdict, twin.strength, twin.record["tests"])
                assert g.wall_s == 0.0
            else:
                assert g.record["pushed_on"] == ["right"] and g.record["push"]["right"]["ending"] == "deflection_limit"
                assert g.record["capture"]["right"]["ending"] == "two_point"
        assert calls["push"] == len({(g.design, g.obj.xc) for g in end + on})  # each push runs once, the rules share it
        before = dict(calls)
        again = run_grasp_study(GRID, store, grasp_runner.engine_grasp_runner(store), stream=io.StringIO())
    assert calls == before and again.trials_run == 0 and 0 < again.skipped_stored <= first.trials_run


def _row(xc, rule, verdict, outcome=Outcome.DEFLECTION_LIMIT, tested=True, pushed_on=("right",)):
    return GraspRow(OPTIMUM, GraspObject(0.9, xc), Scenario(), rule, outcome, Finger.RIGHT, ContactSite.TIP, tested,
                    Status.OK, verdict=verdict if tested else None, strength=1.0 if tested else math.nan,
                    record={"pushed_on": list(pushed_on)})


def test_the_push_on_rules_held_workspace_is_read_outside_in_from_its_own_rows_only():
    grid = SweepGrid(phi_step_deg=5.0, k_ratios=(0.1,), radii=(0.9,), xc_step=0.05)
    from compliant_grasp.models import xc_scan

    xcs = [float(x) for x in xc_scan(OPTIMUM, 0.9, 0.05)]
    # push_end rows: form nowhere; push-on rows: released outermost, then force, then form from the 5th value
    end = [_row(x, "push_end", "force", Outcome.SUCCESS, pushed_on=()) for x in xcs]
    on = [_row(xcs[0], PUSH_ON_RULE, None, Outcome.RELEASED, tested=False)]
    on += [_row(x, PUSH_ON_RULE, "force") for x in xcs[1:4]] + [_row(x, PUSH_ON_RULE, "form") for x in xcs[4:]]
    cell = (25.0, 45.0, 0.1, 0.9)
    scans = load_held_scans(end + on, grid, PUSH_ON_RULE)
    assert [g.stop_rule for _, g in scans.scans[cell]] == [PUSH_ON_RULE] * len(xcs) and scans.full[cell]
    form = scans.workspace(HeldCriterion("form")).cells[cell]
    force = scans.workspace(HeldCriterion("force")).cells[cell]
    assert (form.xc_max, form.outcome_beyond) == (xcs[4], Outcome.DEFLECTION_LIMIT)
    assert (force.xc_max, force.outcome_beyond) == (xcs[1], Outcome.RELEASED)  # released after its capture
    assert load_held_scans(end + on, grid, "push_end").workspace(HeldCriterion("form")).cells[cell].xc_max is None
    assert held_outcome(on[0], HeldCriterion("force"), PUSH_ON_RULE) is Outcome.RELEASED
    assert views_of("push_end") == ("two_point", "push_end") and views_of(PUSH_ON_RULE) == (PUSH_ON_RULE,)


def test_a_push_on_of_actuate_pushes_is_refused_with_one_line():
    trial = replace(fake_trial(OPTIMUM, GraspObject(0.9, 0.05), Scenario(link1_policy="actuate"), backend="engine"),
                    reading=TWO_POINT, fingers=FingersOption.INDEPENDENT)
    with pytest.raises(Exception, match="link1_policy='actuate' is not valid") as e:
        list(grasp_pushon.push_on_grasp_trials([trial]))
    assert "\n" not in str(e.value)


def test_a_capture_pushed_on_is_predicted_from_its_capture_contacts_and_judged_by_the_grasp_after_it():
    from compliant_grasp.analysis.evaluation.grasp_readings import reading_predictions
    from compliant_grasp.models import EQUATOR
    from grasp_records import contact, record

    wrap = [contact(Finger.RIGHT, b) for b in (0.0, 100.0)] + [contact(Finger.LEFT, b) for b in (0.0, 100.0)]
    # the capture reached 120 deg (the equator reading passes), the push on ended at the deflection limit, form
    pushed_on = record(wrap, verdict="form", capture_deg=(30.0, 120.0), ending=Ending.DEFLECTION_LIMIT)
    never = record(wrap, verdict="form", capture_deg=(30.0,), ending=Ending.DEFLECTION_LIMIT)  # never captured
    table = reading_predictions([pushed_on, never], readings=(EQUATOR,), captured=[True, False])
    score = table.score("equator", "form")
    assert (score.n, score.correct, score.false_failures) == (2, 1, 1)  # the capture predicted, the other not
    plain = reading_predictions([pushed_on, never], readings=(EQUATOR,)).score("equator", "form")
    assert plain.correct == 0  # without the capture flag a deflection-limit ending predicts failure
