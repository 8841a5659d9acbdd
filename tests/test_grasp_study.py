"""The grasp study's store table, held-workspace scan and resume, on the fake grasp tests (tests/fake_grasp.py)."""

import io
import math

import pytest

from compliant_grasp.analysis.evaluation import evaluate
from compliant_grasp.analysis.evaluation.held import (
    STOP_RULES, HeldCriterion, criteria, held_outcome, load_held_scans, scan_cell,
)
from compliant_grasp.analysis.store import ResultStore, StoreError
from compliant_grasp.analysis.store.grasp_table import GraspRow, GraspTable
from compliant_grasp.analysis.studies.grasp_study import run_grasp_study
from compliant_grasp.models import (
    ContactSite, Finger, FingerDesign, GraspObject, Outcome, ParameterError, Scenario, Status, SweepGrid,
)

from fake_grasp import Killed, fake_grasp_row, fake_grasp_runner

GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(0.1, 1.0, 10.0), radii=(0.1, 0.5, 0.9), xc_step=0.05)
SPEC = (FingerDesign(30.0, 30.0, 1.0), GraspObject(0.5, 0.1), Scenario())


def _row(xc, verdict, strength, outcome=Outcome.SUCCESS, tested=True):
    return GraspRow(FingerDesign(30.0, 30.0, 1.0), GraspObject(0.5, xc), Scenario(), "push_end", outcome,
                    Finger.RIGHT, ContactSite.TIP, tested, Status.OK, verdict=verdict if tested else None,
                    strength=strength if tested else math.nan)


def test_grasp_rows_round_trip_and_never_duplicate(tmp_path):
    path = tmp_path / "s.sqlite"
    row = fake_grasp_row(SPEC, "push_end")
    assert row.tested and row.verdict in ("form", "force", "none")
    with ResultStore(path) as store:
        table = GraspTable(store)
        keyed = [row.__class__(**{**row.__dict__, "key": "k1", "version": "v"})]
        assert table.put(keyed, {"e": 1}, {"g": 2}) == 1
        assert table.put(keyed, {"e": 1}, {"g": 2}) == 0  # a rerun adds nothing
        (back,) = table.rows()
    assert (back.verdict, back.strength, back.push_outcome, back.tested) == (row.verdict, row.strength,
                                                                             row.push_outcome, True)
    assert back.record == row.record and back.design == row.design and back.scenario == row.scenario
    with ResultStore(path, readonly=True) as store:  # a read-only store reads the table too
        assert len(GraspTable(store).rows(stop_rule="push_end")) == 1
        assert GraspTable(store).rows(stop_rule="two_point") == []


def test_a_store_without_a_grasp_table_reads_as_empty_and_a_newer_table_is_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultStore(path):
        pass
    with ResultStore(path, readonly=True) as store:
        assert GraspTable(store).rows() == []
    with ResultStore(path) as store:
        GraspTable(store)
        store._db.execute("INSERT INTO grasp_schema (version) VALUES (99)")
        store._db.commit()
    with ResultStore(path) as store, pytest.raises(StoreError, match="grasp table schema 99"):
        GraspTable(store)


def test_criteria_order_and_what_each_holds():
    form, force, s1, s2, s3 = criteria((1.0, 2.0, 3.0))
    assert [c.name for c in criteria((1, 2, 3))] == ["form", "force", "strength>=1", "strength>=2", "strength>=3"]
    g = _row(0.1, "force", 2.5)
    assert (form.holds(g), force.holds(g), s1.holds(g), s2.holds(g), s3.holds(g)) == (False, True, True, True, False)
    assert force.holds(_row(0.1, "form", 0.0))  # form closure is force closure too
    untested = _row(0.1, None, math.nan, Outcome.RELEASED, tested=False)
    assert not any(c.holds(untested) for c in criteria())
    with pytest.raises(ValueError):
        HeldCriterion("strength")


def test_a_capture_that_does_not_hold_is_incomplete_closure_and_a_limit_stays_a_limit():
    form = HeldCriterion("form")
    assert held_outcome(_row(0.3, "none", 0.5), form) is Outcome.INCOMPLETE_CLOSURE
    assert held_outcome(_row(0.3, "none", 0.5, Outcome.DEFLECTION_LIMIT), form) is Outcome.DEFLECTION_LIMIT
    assert held_outcome(_row(0.3, "form", 0.5, Outcome.DEFLECTION_LIMIT), form) is Outcome.SUCCESS


def test_the_scan_takes_the_outermost_held_value_and_the_outcome_just_outside():
    ordered = [(0.4, _row(0.4, None, 0, Outcome.RELEASED, tested=False)), (0.35, _row(0.35, "none", 0.2)),
               (0.3, _row(0.3, "force", 1.5, Outcome.DEFLECTION_LIMIT)), (0.25, _row(0.25, "form", 3.0))]
    force = scan_cell(ordered, HeldCriterion("force"), full=False, step=0.05)
    assert (force.xc_max, force.outcome_beyond, force.xc_beyond, force.complete) == (
        0.3, Outcome.INCOMPLETE_CLOSURE, 0.35, True)
    form = scan_cell(ordered, HeldCriterion("form"), full=False, step=0.05)
    assert (form.xc_max, form.outcome_beyond) == (0.25, Outcome.DEFLECTION_LIMIT)
    never = scan_cell(ordered, HeldCriterion("strength", 5.0), full=False, step=0.05)
    assert never.xc_max is None and not never.complete  # the scan stopped before its end: not known
    assert scan_cell(ordered, HeldCriterion("strength", 5.0), full=True, step=0.05).complete


def _workspaces(store):
    rows = GraspTable(store).rows()
    out = {}
    for rule in STOP_RULES:
        scans = load_held_scans(rows, GRID, rule)
        for c in criteria():
            ws = scans.workspace(c)
            out[rule, c.name] = {cell: (w.xc_max, w.outcome_beyond, w.complete) for cell, w in ws.cells.items()}
    return out


def test_a_killed_study_resumes_to_the_clean_runs_workspaces(tmp_path):
    clean, killed = tmp_path / "clean.sqlite", tmp_path / "killed.sqlite"
    with ResultStore(clean) as store:
        s = run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO())
        want = _workspaces(store)
    assert s.errors == 0 and s.grasp_tested > 0 and s.skipped_stored == 0
    with ResultStore(killed) as store:
        with pytest.raises(Killed):
            run_grasp_study(GRID, store, fake_grasp_runner(fail_after=40), stream=io.StringIO())
        assert 0 < GraspTable(store).count() <= 40
        again = run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO())
        assert 0 < again.skipped_stored <= 40  # values stored past a scan's close are not visited again
        assert _workspaces(store) == want
        rerun = run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO())
    assert rerun.trials_run == 0  # a finished study runs nothing again


def test_every_scan_closes_at_its_strictest_criteria_first_held_value_and_every_cell_is_complete(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO())
        rows = GraspTable(store).rows()
    for rule in STOP_RULES:
        ws = load_held_scans(rows, GRID, rule).workspace(HeldCriterion("form"))
        assert ws.cells and all(w.complete for w in ws.cells.values())
        assert all(w.xc_max is not None for w in ws.cells.values())  # the fake is form-closed below edge - 0.15


def test_grasping_wherever_the_push_ends_holds_at_least_as_far_out_as_grasping_at_captures_only(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO())
        rows = GraspTable(store).rows()
    paper = load_held_scans(rows, GRID, "two_point").workspace(HeldCriterion("force"))
    onward = load_held_scans(rows, GRID, "push_end").workspace(HeldCriterion("force"))
    assert all(onward.cells[c].value >= paper.cells[c].value for c in paper.cells)
    assert any(onward.cells[c].value > paper.cells[c].value for c in paper.cells)


def test_the_claims_are_evaluated_on_a_held_workspace(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO())
        ws = load_held_scans(GraspTable(store).rows(), GRID, "two_point").workspace(HeldCriterion("force"))
    verdicts = evaluate(ws)
    assert len(verdicts) == 9 and any(c.verdict is not None for c in verdicts)
    assert "held=force" in ws.label()


@pytest.mark.parametrize("kw, match", [({"stop_rules": ("sideways",)}, "stop rule 'sideways'"),
                                       ({"chunk": 0}, "chunk=0")])
def test_bad_study_options_are_refused_with_one_line(tmp_path, kw, match):
    with ResultStore(tmp_path / "s.sqlite") as store, pytest.raises(ParameterError, match=match) as e:
        run_grasp_study(GRID, store, fake_grasp_runner(), stream=io.StringIO(), **kw)
    assert "\n" not in str(e.value)


def test_a_stored_row_gives_back_its_push_and_its_grasp_tests(tmp_path):
    row = fake_grasp_row((FingerDesign(30.0, 30.0, 1.0), GraspObject(0.5, 0.05), Scenario()), "push_end")
    with ResultStore(tmp_path / "s.sqlite") as store:
        table = GraspTable(store)
        table.put([row.__class__(**{**row.__dict__, "key": "k"})], None, None)
        (back,) = table.rows()
    assert len(back.tests()) == 2 and {t.finger for t in back.tests()} == {Finger.RIGHT, Finger.LEFT}
    assert [t.hold for t in back.tests()] == [t.hold for t in row.tests()]
    assert [t.closed for t in back.tests()] == [t.closed for t in row.tests()]
    assert back.push().outcome == row.push().outcome and back.push().right.contacts == row.push().right.contacts
    assert back.verdict == "form" and back.judged("two_point") == ("form", back.tests()[0].hold.strength_min)


def test_the_grasp_page_shows_held_maxima_claims_and_the_theory_comparison(tmp_path):
    from compliant_grasp.analysis.jobs.grasp import run_grasp

    small = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.9,), xc_step=0.1)
    page, summary = run_grasp(small, tmp_path / "s.sqlite", tmp_path / "out", stream=io.StringIO(),
                              runner=fake_grasp_runner())
    import json

    numbers = json.loads((tmp_path / "out" / "grasp.json").read_text())
    text = page.read_text()
    assert "Grasps that hold" in text and "paper&#x27;s claims holding" in text or "claims holding" in text
    assert {h["stop_rule"] for h in numbers["held"]} == {"two_point", "push_end", "deflection_limit"}
    assert len(numbers["held"]) == 3 * 5 and numbers["grasp_tested"] == summary.grasp_tested
    theory = numbers["theory"]["two_point"]
    assert theory["verdict_agreement"]["judged"] > 0 and numbers["figures"]
    assert theory["readings"]["readings"][0] == "two_point" and "counts" in theory["mirror"]
    assert (tmp_path / "out" / numbers["figures"][0]["png"]).exists()


@pytest.mark.parametrize("argv, needle", [
    (["--grip-torque", "99"], "--grip-torque=99.0 is out of range"),
    (["--phi-step", "15", "--designs", "25/45"], "--designs 25/45 is not on the grid"),
    (["--designs", "80/20"], "'80/20' is not valid"),
    (["--chunk", "0"], "--chunk"),
])
def test_bad_grasp_command_options_give_one_line_and_exit_2(tmp_path, capsys, argv, needle):
    from compliant_grasp.analysis.cli.main import main

    try:
        rc = main(["grasp", "--store", str(tmp_path / "s.sqlite"), "-o", str(tmp_path / "out"), *argv])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err.strip()
    assert rc == 2 and needle in err and len(err.splitlines()) == 1


def test_report_only_writes_the_page_of_a_stopped_study_without_simulating(tmp_path, capsys):
    from compliant_grasp.analysis.cli.main import main
    from compliant_grasp.analysis.runs.grasp_runner import grasp_version

    small = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.9,), xc_step=0.1)
    with ResultStore(tmp_path / "s.sqlite") as store:
        run_grasp_study(small, store, fake_grasp_runner(version=grasp_version()), stream=io.StringIO())
    rc = main(["grasp", "--report-only", "--friction", "0", "--phi-step", "45", "--k-ratio", "1", "--r", "0.9",
               "--xc-step", "0.1",
               "--store", str(tmp_path / "s.sqlite"), "-o", str(tmp_path / "out")])
    assert rc == 0 and (tmp_path / "out" / "grasp.html").exists()
    import json

    numbers = json.loads((tmp_path / "out" / "grasp.json").read_text())
    assert numbers["tests"] > 0 and numbers["study"] is None


def test_a_study_without_its_page_stores_every_test_and_writes_nothing(tmp_path):
    from compliant_grasp.analysis.jobs.grasp import run_grasp

    small = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.9,), xc_step=0.1)
    runner = fake_grasp_runner()
    page, summary = run_grasp(small, tmp_path / "s.sqlite", tmp_path / "out", runner=runner, page=False,
                              stream=io.StringIO())
    assert page is None and not (tmp_path / "out").exists() and summary.trials_run > 0
    again, rerun = run_grasp(small, tmp_path / "s.sqlite", tmp_path / "out", runner=runner, friction_cases=0,
                             stream=io.StringIO())
    assert rerun.trials_run == 0 and again.exists()  # the stored tests are the page's


def test_the_engine_runner_reuses_stored_pushes_runs_the_missing_ones_and_groups_tests_by_trial(tmp_path, monkeypatch):
    """The runner's wiring with the engine's two calls stood in for: a stored push is not run again, a missing one
    is run and stored in the trials table, and each trial's row gets its own fingers' grasp tests."""
    from compliant_grasp import sim
    from compliant_grasp.analysis.runs import grasp_runner
    from fake_backend import fake_trial
    from fake_grasp import _fake_test

    ran = []

    def run_trials(specs, options=None, stats=None):
        ran.extend(specs)
        yield [fake_trial(*s, backend="engine") for s in specs]

    def grasp_trials(trials, engine=None, options=None, nthread=0):
        for t in trials:
            for f in (t.right, t.left):
                if f.ending.value in ("two_point", "deflection_limit", "jammed"):
                    yield _fake_test(t.design, t.obj, t.scenario, f)

    monkeypatch.setattr(sim, "run_trials", run_trials)
    monkeypatch.setattr(sim, "grasp_trials", grasp_trials)
    design = FingerDesign(30.0, 30.0, 1.0)
    specs = [(design, GraspObject(0.5, xc), Scenario()) for xc in (0.05, 0.3, 1.5)]
    with ResultStore(tmp_path / "s.sqlite") as store:
        store.put([fake_trial(*specs[0], backend="engine")], sim.DEFAULT_OPTIONS.as_dict())
        runner = grasp_runner.engine_grasp_runner(store)
        (group,) = list(runner.run([(s, "push_end") for s in specs]))
        assert ran == specs[1:] and store.count("engine") == 3
    by_xc = {g.obj.xc: g for g in group}
    assert len(by_xc[0.05].tests()) == 2 and {t.obj.xc for t in by_xc[0.05].tests()} == {0.05}
    assert by_xc[1.5].tested is False and by_xc[1.5].push_outcome is not None
    with pytest.raises(ParameterError, match="stop rule 'sideways' is not simulated"):
        list(runner.run([(specs[0], "sideways")]))


def test_the_friction_reruns_hold_the_same_trial_at_each_cases_two_frictions(tmp_path, monkeypatch):
    from compliant_grasp import sim
    from compliant_grasp.analysis.evaluation.grasp_friction import FrictionCase
    from compliant_grasp.analysis.runs import grasp_runner
    from fake_backend import fake_trial
    from fake_grasp import _fake_test

    asked = []

    def grasp_trials(trials, engine=None, options=None, nthread=0):
        for t in trials:
            asked.append((t.obj.xc, options.hold_mu))
            yield _fake_test(t.design, t.obj, t.scenario, t.right)

    monkeypatch.setattr(sim, "grasp_trials", grasp_trials)
    spec = (FingerDesign(30.0, 30.0, 1.0), GraspObject(0.5, 0.05), Scenario())
    with ResultStore(tmp_path / "s.sqlite") as store:
        store.put([fake_trial(*spec, backend="engine")], sim.DEFAULT_OPTIONS.as_dict())
        test = _fake_test(*spec, fake_trial(*spec, backend="engine").right)
        cases = [FrictionCase(0, "a", 0.5, 0.4, 0.625), FrictionCase(0, "b", 1.0, 0.8, 1.25)]
        run, low, high = grasp_runner.engine_friction_holds(store, limit=1)([test], cases)
    assert run == cases[:1] and asked == [(0.05, 0.4), (0.05, 0.625)]
    assert low[0] == test.hold and high[0] == test.hold
