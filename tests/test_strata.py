"""The stratified verdict, the snap statistics and jam classes on a synthetic store of stand-in backends.

The stand-in (tests/fake_backend.py) snaps on designs with phi1 >= 45 deg in
its right finger's two-point branch (under jam_rule=stop that push ends
jammed); its right finger decides every trial (it touches first, the left
finger never succeeds), so the strata can be recounted here from first
principles.
"""

import pytest

from compliant_grasp.analysis.evaluation import (
    SNAP_TRAVEL_TOL, confusion, jam_classes, load_scans, snap_counts, snap_decided, snap_matches, strata,
    strata_headline, workspace,
)
from compliant_grasp.analysis.runs import run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import Ending, JamRule, Link1Policy, Scenario, SweepGrid

from fake_backend import JAM_MESSAGE, SNAP_TRAVEL, fake_runner

GRID = SweepGrid(phi_step_deg=30.0, xc_step=0.05, k_ratios=(0.1, 10.0), radii=(0.5,))


def _sweep(store, runner, rule=JamRule.SNAP):
    with open("/dev/null", "w") as null:
        run_sweep(GRID, runner, store, Scenario(jam_rule=rule), stream=null)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """analytic under both jam rules; engine_near (snaps 0.002 l later, edge 0.03 further out) and
    engine_far (snaps 0.02 l later) under the default rule."""
    s = ResultStore(tmp_path_factory.mktemp("strata") / "s.sqlite")
    _sweep(s, fake_runner("analytic"))
    _sweep(s, fake_runner("analytic"), JamRule.STOP)
    _sweep(s, fake_runner("engine_near", shift=0.03, snap_dt=0.002))
    _sweep(s, fake_runner("engine_far", snap_dt=0.02))
    _sweep(s, fake_runner("twin"))
    yield s
    s.close()


def _degenerate(cell):
    return cell[0] == 0.0 or cell[1] == 0.0


def test_load_scans_selects_one_jam_rule(store):
    snap = load_scans(store, "analytic", GRID)
    stop = load_scans(store, "analytic", GRID, jam_rule="stop")
    assert snap.jam_rule is JamRule.SNAP and stop.jam_rule is JamRule.STOP
    assert snap.n_trials == stop.n_trials > 0
    assert snap.n_trials + stop.n_trials == len(store.trials("analytic"))
    for scans, rule in ((snap, JamRule.SNAP), (stop, JamRule.STOP)):
        for trials in scans.cells.values():
            assert all(t.scenario.jam_rule is rule for t in trials.values())
    jammed = [t for tr in stop.cells.values() for t in tr.values() if t.right.ending is Ending.JAMMED]
    assert jammed and all(t.design.phi1_deg >= 45 for t in jammed)
    assert not any(t.right.ending is Ending.JAMMED for tr in snap.cells.values() for t in tr.values())
    assert workspace(stop).label().endswith("jam_rule=stop")


def test_strata_partition_the_matched_trials_and_recount(store):
    a, b = load_scans(store, "analytic", GRID), load_scans(store, "engine_near", GRID)
    wa, wb = workspace(a), workspace(b)
    st = strata(a, b, wa, wb)
    conf = confusion(a, b)
    assert sum(s.matched for s in st.strata) == conf.total > 0
    assert sum(s.agreeing for s in st.strata) == conf.agreeing
    expect = {"quasi_static": 0, "snap": 0, "degenerate": 0}
    for cell, trials in a.cells.items():
        for xc, ta in trials.items():
            tb = b.cells.get(cell, {}).get(xc)
            if tb is None:
                continue
            key = "degenerate" if _degenerate(cell) else ("snap" if ta.right.snaps or tb.right.snaps else "quasi_static")
            expect[key] += 1
    assert {s.name: s.matched for s in st.strata} == expect
    assert all(v > 0 for v in expect.values())
    compared = sum(1 for c, w in wa.cells.items() if w.complete and wb.cells[c].complete)
    assert sum(s.designs for s in st.strata) == compared
    # the engine's edge lies 0.03 l further out: no design agrees within 0.02 where both succeed
    assert st.get("quasi_static").within_002 < st.get("quasi_static").designs


def test_identical_backends_agree_in_every_stratum(store):
    a, b = load_scans(store, "analytic", GRID), load_scans(store, "twin", GRID)
    st = strata(a, b, workspace(a), workspace(b))
    for s in st.strata:
        assert s.matched > 0 and s.agreeing == s.matched
        assert s.designs == 0 or s.within_001 == s.designs
    head, text = strata_headline(st)
    assert head.startswith("MuJoCo reproduces the analytic mechanics in every stratum")
    assert "100.0 %" in text and "jam_rule=snap" in text


def test_snap_decided_is_where_the_rules_differ(store):
    snap = load_scans(store, "analytic", GRID)
    stop = load_scans(store, "analytic", GRID, jam_rule=JamRule.STOP)
    dec = snap_decided(snap, stop)
    snapped = sum(1 for tr in snap.cells.values() for t in tr.values() if t.right.snaps)
    assert dec.compared == snap.n_trials
    assert dec.decided == snapped > 0
    assert all(c[0] >= 45 for c in dec.per_cell)
    assert {stop_o for stop_o, _ in dec.changes} == {"jammed"}
    assert snap_decided(snap, snap).decided == 0


def test_snap_counts_and_matches(store):
    a = load_scans(store, "analytic", GRID)
    counts = snap_counts(a)
    assert counts.snapped == counts.events == counts.landed["tip_slide"] > 0
    assert sum(counts.ended.values()) == counts.snapped
    near = snap_matches(a, load_scans(store, "engine_near", GRID))
    far = snap_matches(a, load_scans(store, "engine_far", GRID))
    assert 0.002 < SNAP_TRAVEL_TOL < 0.02
    assert near.both > 0 and near.matched == near.both
    assert far.both > 0 and far.matched == far.near == 0
    assert near.near == near.both and near.landed_pairs == {("tip_slide", "tip_slide"): near.both}
    # the settled rule compares where the fingers came to rest, not when: the late stand-in lands alike
    assert near.settled == near.both and far.settled == far.both
    cell, xc, finger = near.examples[0]
    assert cell[0] >= 45 and finger.value == "right"
    t = a.trial(cell, xc)
    assert t.right.snaps[0].travel == pytest.approx(SNAP_TRAVEL, abs=1e-12)


def test_jam_classes_count_each_message(store):
    stop = load_scans(store, "analytic", GRID, jam_rule=JamRule.STOP)
    classes = jam_classes(stop)
    jammed = sum(f.ending is Ending.JAMMED for tr in stop.cells.values() for t in tr.values() for f in (t.right, t.left))
    assert [c.message for c in classes] == [JAM_MESSAGE]
    assert classes[0].count == jammed > 0 and classes[0].jam_rule == "stop"
    assert classes[0].degenerate == sum(1 for c, tr in stop.cells.items() for t in tr.values()
                                        if _degenerate(c) and t.right.ending is Ending.JAMMED)
    assert jam_classes(load_scans(store, "analytic", GRID)) == []
    assert load_scans(store, "analytic", GRID, Link1Policy.PUSH).policy is Link1Policy.PUSH
