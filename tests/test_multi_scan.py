"""The multi-fidelity sweep (problem.md section 7.8) on a stand-in backend whose workspace edge moves with the
push speed: the sweep stores both speeds' trials, each with its speed; the scans it makes up give the
single-speed scan's (xc)max and outcome beyond; and a sweep killed at any point and resumed makes up the same
scans as an uninterrupted one."""

import os
import random
from collections import Counter

import pytest

from compliant_grasp.analysis.evaluation import load_scans, workspace
from compliant_grasp.analysis.runs import STOP, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import EngineScan, Outcome, Scenario, SweepGrid, TrialQueue

from fake_backend import fake_runner, fake_trial

GRID = SweepGrid(15.0, (0.1,), (0.5, 0.9), 2.0, 0.04)
PLAN = EngineScan("multi", fast_speed=0.4, margin=2, chunk=3)
SHIFT = 0.14  # the fast speed's edge, outwards or inwards by 3.5 xc steps


class Killed(Exception):
    pass


def runner(kill_after=None):
    base = fake_runner("engine", {"stand_in": True}, chunk=3, speed_shift=SHIFT, stop=STOP)
    if kill_after is None:
        return base

    def run(specs):
        for n, group in enumerate(base.run(specs)):
            if n >= kill_after:
                raise Killed
            yield group

    return type(base)(base.name, base.options, run, base.chunk, base.stop)


def sweep(store, plan=PLAN, kill_after=None):
    return run_sweep(GRID, runner(kill_after), store, Scenario(), stream=open(os.devnull, "w"), plan=plan,
                     commit_s=0.01)


def scans_of(store, plan=PLAN):
    scans = load_scans(store, "engine", GRID, options={"stand_in": True}, cut=STOP, push_speed=0.1, plan=plan)
    return {c: {x: (t.scenario.push_speed, t.right.ending) for x, t in s.items()} for c, s in scans.cells.items()}, \
        workspace(scans)


@pytest.fixture(scope="module")
def clean():
    store = ResultStore(":memory:")
    summary = sweep(store)
    return store, summary


def test_both_speeds_are_stored_and_each_row_says_which(clean):
    store, summary = clean
    speeds = {t.scenario.push_speed for t in store.trials("engine")}
    assert speeds == {0.1, 0.4}
    assert 0 < summary.certified_run < summary.trials_run
    # every certified trial the plan read is stored; one a walk queued ahead and the plan never read ran, unstored
    stored = sum(t.scenario.push_speed == 0.1 for t in store.trials("engine"))
    assert 0 < stored <= summary.certified_run


def test_a_straight_finger_runs_at_the_certified_speed_only(clean):
    store, _ = clean
    straight = [t for t in store.trials("engine") if t.design.phi2_deg == 0.0]
    bent = [t for t in store.trials("engine") if t.design.phi2_deg != 0.0]
    assert straight and all(t.scenario.push_speed == 0.1 for t in straight)
    assert any(t.scenario.push_speed == 0.4 for t in bent)


def test_the_multi_scan_gives_the_single_scans_workspace(clean):
    store, _ = clean
    _, multi = scans_of(store)
    single_store = ResultStore(":memory:")
    sweep(single_store, EngineScan("single"))
    _, single = scans_of(single_store, EngineScan("single"))
    assert multi.cells.keys() == single.cells.keys()
    moved = 0
    for cell, w in single.cells.items():
        m = multi.cells[cell]
        assert (m.xc_max, m.outcome_beyond, m.complete) == (w.xc_max, w.outcome_beyond, w.complete), cell
        moved += m.complete
    assert moved == len(single.cells)


def test_the_fast_edge_really_differs_from_the_certified_one(clean):
    """The stand-in's fast scan alone would give another (xc)max: the certified trials make the difference."""
    store, _ = clean
    fast = load_scans(store, "engine", GRID, options={"stand_in": True}, cut=STOP, push_speed=0.4)
    _, multi = scans_of(store)
    fast_ws = workspace(fast)
    assert any(fast_ws.cells[c].xc_max != multi.cells[c].xc_max for c in multi.cells)


@pytest.mark.parametrize("kill_after", [5, 60, 200, 500])
def test_a_killed_and_resumed_sweep_makes_up_the_same_scans(clean, kill_after):
    store, _ = clean
    want, _ = scans_of(store)
    resumed = ResultStore(":memory:")
    with pytest.raises(Killed):
        sweep(resumed, kill_after=kill_after)
    partial = len(resumed.trials("engine"))
    again = sweep(resumed)
    assert again.skipped_stored > 0 or partial == 0
    got, _ = scans_of(resumed)
    assert got == want


def _stored(store, speed):
    """cell -> [(xc, outcome under the stop reading)] of the stored engine trials at one push speed, outside in."""
    out = {}
    for t in store.trials("engine"):
        if t.scenario.push_speed == speed:
            d = t.design
            cell = (d.phi1_deg, d.phi2_deg, d.k_ratio, t.obj.r)
            out.setdefault(cell, []).append((t.obj.xc, t.trial().outcome_under(*STOP)[0]))
    return {c: sorted(x, key=lambda v: -v[0]) for c, x in out.items()}


@pytest.mark.parametrize("lookahead", [3, 8])
def test_trials_queued_inward_of_a_first_success_are_withdrawn(lookahead):
    """The stand-in backend takes one queued trial at a time, so every trial a scan queued inward of its first
    success still waits when that success comes back: a single-speed scan stores its values down to its first
    success and no further, whatever its lookahead, and so does a multi-fidelity scan's fast pass; a walk at
    the certified speed keeps only the values its rounds ask for (less than a round inward of its success)."""
    stores = {}
    for kind in ("single", "multi"):
        stores[kind] = ResultStore(":memory:")
        run_sweep(GRID, fake_runner("engine", {"stand_in": True}, chunk=lookahead, speed_shift=SHIFT, stop=STOP),
                  stores[kind], Scenario(), stream=open(os.devnull, "w"), plan=PLAN if kind == "multi" else
                  EngineScan("single"))
    single, _ = scans_of(stores["single"], EngineScan("single"))
    assert {c: [x for x, _ in s] for c, s in _stored(stores["single"], 0.1).items()} == \
        {c: sorted(s, reverse=True) for c, s in single.items()}
    fast = _stored(stores["multi"], 0.4)
    assert fast
    for cell, scan in fast.items():
        wins = [x for x, o in scan if o is Outcome.SUCCESS]
        assert not wins or scan[-1][0] == wins[0], cell
    walked = {c: s for c, s in _stored(stores["multi"], 0.1).items() if c[1] == 0.0}
    assert walked
    for cell, scan in walked.items():
        assert len(scan) < len(single[cell]) + PLAN.chunk, cell


def _spec_key(spec):
    design, obj, scenario = spec
    return design.phi1_deg, design.phi2_deg, design.k_ratio, obj.r, obj.xc, scenario.push_speed


def shuffling_runner(seed, slots, taken):
    """The stand-in backend with `slots` trials running at once, each ending at a seeded random moment: it takes
    queued trials while a slot is free and returns a random one of those running (recorded in taken)."""
    base = fake_runner("engine", {"stand_in": True}, chunk=8, speed_shift=SHIFT, stop=STOP)

    def run(queue):
        rng, running = random.Random(seed), []
        while True:
            while len(running) < slots and (spec := queue.take()) is not None:
                running.append(spec)
                taken.append(_spec_key(spec))
            if not running:
                return
            design, obj, scenario = running.pop(rng.randrange(len(running)))
            yield [fake_trial(design, obj, scenario, "engine", speed_shift=SHIFT)]

    return type(base)(base.name, base.options, run, base.chunk, base.stop)


@pytest.mark.parametrize("kind", ["single", "multi"])
@pytest.mark.parametrize("seed", [3, 17])
def test_outcomes_in_any_order_make_up_the_same_scans_and_withdrawn_trials_never_run(clean, kind, seed, monkeypatch):
    """The sweep reconciles each scan with its plan as outcomes arrive, in whatever order: the scans equal those
    of a sweep whose outcomes arrive in queue order, no trial runs twice, and a withdrawn trial never runs
    (every queued trial either runs once or is withdrawn)."""
    plan = PLAN if kind == "multi" else EngineScan("single")
    if kind == "multi":
        want = scans_of(clean[0])
    else:
        reference = ResultStore(":memory:")
        sweep(reference, plan)
        want = scans_of(reference, plan)
    puts, withdrawn, taken = Counter(), Counter(), []
    put, withdraw = TrialQueue.put, TrialQueue.withdraw

    def counted_put(self, spec):
        puts[_spec_key(spec)] += 1
        return put(self, spec)

    def counted_withdraw(self, ticket):
        done = withdraw(self, ticket)
        withdrawn[_spec_key(ticket.spec)] += done
        return done

    monkeypatch.setattr(TrialQueue, "put", counted_put)
    monkeypatch.setattr(TrialQueue, "withdraw", counted_withdraw)
    store = ResultStore(":memory:")
    summary = run_sweep(GRID, shuffling_runner(seed, 12, taken), store, Scenario(), stream=open(os.devnull, "w"),
                        plan=plan, commit_s=0.01)
    got = scans_of(store, plan)
    assert got[0] == want[0]
    assert [(c, w.xc_max, w.outcome_beyond) for c, w in got[1].cells.items()] == \
        [(c, w.xc_max, w.outcome_beyond) for c, w in want[1].cells.items()]
    reference_store = clean[0] if kind == "multi" else reference
    stored = sorted(t.key for t in store.trials("engine"))
    assert stored == sorted(t.key for t in reference_store.trials("engine"))  # the stored set: outcomes alone
    ran = Counter(taken)
    assert max(ran.values()) == 1 and len(taken) == summary.trials_run
    assert sum(withdrawn.values()) > 0  # outcomes arriving out of order leave trials no longer wanted
    assert all(ran[k] == puts[k] - withdrawn[k] for k in puts | ran)
