"""The multi-fidelity scan's plan (models.scan_plan, problem.md section 7.8): what it certifies, and that the
scan it makes up depends on trial outcomes only, never on the order or the batches the trials ran in."""

import random

import pytest
from hypothesis import given, settings, strategies as st

from compliant_grasp.models import EngineScan, FingerDesign, Outcome, ParameterError, replay, xc_max_from
from compliant_grasp.models.scan_plan import CERTIFIED, FAST, MISSING

S, R, J, D = Outcome.SUCCESS, Outcome.RELEASED, Outcome.JAMMED, Outcome.DEFLECTION_LIMIT
PLAN = EngineScan(kind="multi", margin=2, chunk=3, recheck=())  # the plan's structure without the rechecked outcomes
BENT = FingerDesign(25.0, 45.0, 1.0)  # not degenerate
AT_LIMIT = FingerDesign(0.0, 45.0, 1.0)  # degenerate: phi1 = 0
STRAIGHT = FingerDesign(30.0, 0.0, 1.0)  # degenerate: phi2 = 0, never scanned fast
DESIGNS = {"bent": BENT, "at_limit": AT_LIMIT, "straight": STRAIGHT}


def full(labels):
    return lambda i: labels[i]


def run_to_end(fast, certified, plan=PLAN, design=BENT):
    """Replay with every trial available; (replay, the certified values looked up)."""
    asked = set()

    def cert(i):
        asked.add(i)
        return certified[i]

    return replay(len(fast), full(fast), cert, plan, design), asked


def test_agreeing_speeds_certify_the_first_success_its_margin_and_each_outcome_change():
    fast = [R, R, R, J, J, S, S, S]
    state, asked = run_to_end(fast, fast)
    assert state.done and not state.wanted
    # first success at 5: 3, 4, 5; the change R->J at 2|3
    assert asked == {2, 3, 4, 5}
    assert state.merged == ((0, FAST), (1, FAST), (2, CERTIFIED), (3, CERTIFIED), (4, CERTIFIED), (5, CERTIFIED))


def test_a_failed_certified_success_goes_on_inward_at_the_certified_speed_only():
    fast = [R, R, S, S, S, S, S, S]
    cert = [R, R, R, J, S, S, S, S]
    state, asked = run_to_end(fast, cert)
    merged = dict(state.merged)
    assert state.done
    assert max(merged) == 4 and all(merged[i] == CERTIFIED for i in (2, 3, 4))
    # the margin outside the certified first success is certified too
    assert {2, 3, 4} <= asked
    scan = xc_max_from([1 - 0.1 * i for i in merged], [cert[i] if s == CERTIFIED else fast[i] for i, s in state.merged])
    assert scan.xc_max == pytest.approx(0.6) and scan.outcome_beyond is J


def test_a_certified_success_outside_the_fast_one_moves_the_margin_out():
    fast = [R, R, R, J, J, J, S, S]
    cert = [R, R, R, S, S, S, S, S]  # the boundary 2|3 is certified and succeeds at 3
    state, asked = run_to_end(fast, cert)
    assert dict(state.merged) == {0: FAST, 1: CERTIFIED, 2: CERTIFIED, 3: CERTIFIED}
    assert {1, 2, 3} <= asked


def test_fast_errors_are_certified_and_no_success_certifies_the_innermost_values_of_a_degenerate_design():
    fast = [R, None, R, R, R, R]
    state, asked = run_to_end(fast, fast, design=AT_LIMIT)
    assert asked == {0, 1, 2, 3, 4, 5} and state.done  # the error and both its changes, the innermost three
    assert len(state.merged) == 6  # no success: the whole scan


def test_no_fast_success_on_a_design_that_is_not_degenerate_walks_the_scan_at_the_certified_speed():
    """A success island hidden in a run of fast deflection limits is found by the certified walk, which stops
    there (chunk values at a time, so at most chunk - 1 values inside it run)."""
    fast = [R, D, D, D, D, D, D, D]
    cert = [R, D, D, S, S, D, D, D]
    state, asked = run_to_end(fast, cert)
    assert dict(state.merged) == {i: CERTIFIED for i in range(4)}
    assert asked == set(range(6))  # two rounds of chunk = 3
    none = [R, D, D, D, D, D, D, D]
    state, asked = run_to_end(fast, none)
    assert asked == set(range(8)) and dict(state.merged) == {i: CERTIFIED for i in range(8)}


def test_a_straight_finger_is_walked_at_the_certified_speed_and_never_looked_up_fast():
    cert = [J, J, D, D, S, D, D, D]

    def no_fast(i):
        raise AssertionError("a straight finger's fast trial was looked up")

    asked = set()

    def lookup(i):
        asked.add(i)
        return cert[i]

    state = replay(len(cert), no_fast, lookup, PLAN, STRAIGHT)
    assert state.done and not state.wanted
    assert dict(state.merged) == {i: CERTIFIED for i in range(5)} and asked == set(range(6))
    assert not PLAN.scans_fast(STRAIGHT) and PLAN.scans_fast(BENT) and PLAN.scans_fast(AT_LIMIT)
    assert not EngineScan().scans_fast(BENT)  # a single-speed scan has no fast pass


def test_jammed_and_released_fast_trials_are_rechecked_by_default():
    fast = [D, D, J, J, J, D, R, R, R, D, S]
    plan = EngineScan(kind="multi", margin=1, chunk=3)
    assert plan.recheck == ("jammed", "released")
    _, asked = run_to_end(fast, fast, plan)
    _, structural = run_to_end(fast, fast, EngineScan(kind="multi", margin=1, chunk=3, recheck=()))
    assert structural == {1, 2, 4, 5, 6, 8, 9, 10}  # the changes and the first success with its margin
    assert asked == structural | {3, 7}


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from([S, R, J, D, None]), min_size=1, max_size=14),
       st.lists(st.sampled_from([S, R, J, D, None]), min_size=14, max_size=14),
       st.integers(0, 2 ** 31), st.integers(1, 4), st.integers(1, 5), st.booleans(), st.sampled_from(sorted(DESIGNS)))
def test_the_scan_is_the_same_whatever_order_and_batches_the_trials_ran_in(fast, cert, seed, margin, chunk,
                                                                          recheck, design):
    """A sweep that runs each round's missing values in random partial batches (a kill, a resume) ends with the
    scan a sweep running whole rounds makes up, and never looks up a value the clean plan does not ask for."""
    plan = EngineScan(kind="multi", margin=margin, chunk=chunk, recheck=("jammed", "released") if recheck else ())
    design = DESIGNS[design]
    n = len(fast)
    cert = cert[:n]
    clean, clean_asked = run_to_end(fast, cert, plan, design)
    rng = random.Random(seed)
    stored: dict[int, object] = {}
    for _ in range(10 * n + 10):
        state = replay(n, full(fast), lambda i: stored.get(i, MISSING), plan, design)
        if state.done:
            break
        missing = [i for i, speed in state.needed if speed == CERTIFIED]
        assert missing == [i for i, _ in state.needed]  # the fast scan is whole
        batch = [i for i in missing if rng.random() < 0.6] or [rng.choice(missing)]
        for i in batch:
            assert i in clean_asked, "a resumed sweep ran a value the clean plan never asks for"
            stored[i] = cert[i]
    assert state.done and state.merged == clean.merged


def test_a_walk_wants_its_missing_values_and_looks_ahead_to_its_first_known_success():
    """A first pass, a single-speed scan and a certified walk are one walk: a round needs its missing values,
    and the rounds after it, as they would run if none of those succeeded, are speculative, up to the lookahead
    and no further than a round holding a known success; known trials are never wanted."""
    single = EngineScan()
    cert = {0: R, 2: D, 5: S}
    state = replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT, lookahead=4)
    assert state.needed == ((1, CERTIFIED),) and state.speculative == ((3, CERTIFIED), (4, CERTIFIED))
    assert state.walking and not state.done and state.merged == ((0, CERTIFIED),)
    assert replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT).speculative == ()
    assert replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT, lookahead=2).wanted == \
        ((1, CERTIFIED), (3, CERTIFIED))
    fast = {0: R, 1: R}
    state = replay(8, lambda i: fast.get(i, MISSING), full([]), PLAN, BENT, lookahead=3)
    assert state.wanted == ((2, FAST), (3, FAST), (4, FAST))  # the fast pass: nothing certified yet
    walked = {0: D, 1: D, 2: D, 4: S}  # chunk 3: round [3, 6) lacks 3 and 5, its success ends the walk
    state = replay(8, full([D] * 8), lambda i: walked.get(i, MISSING), PLAN, BENT, lookahead=8)
    assert state.needed == ((3, CERTIFIED), (5, CERTIFIED)) and state.speculative == ()
    state = replay(9, full([D] * 9), lambda i: {0: D}.get(i, MISSING), PLAN, BENT, lookahead=5)
    assert state.needed == ((1, CERTIFIED), (2, CERTIFIED)) and state.speculative == ((3, CERTIFIED), (4, CERTIFIED),
                                                                                      (5, CERTIFIED))
    certifying = replay(8, full([R, R, R, J, J, S, S, S]), lambda i: MISSING, PLAN, BENT, lookahead=50)
    assert not certifying.walking and certifying.speculative == ()  # a certification round looks nowhere ahead


def test_a_replay_reads_its_rounds_and_never_what_only_its_speculation_looks_at():
    """What the replay's rounds read (the trials a sweep stores) includes the current round's missing values and
    every earlier round's, never the known trials the lookahead only looked at; a later replay reads all a
    former one read; a done replay reads exactly the trials its plan's lookups asked for."""
    single = EngineScan()
    cert = {0: R, 2: D, 3: R, 5: S}
    ahead = replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT, lookahead=6)
    assert ahead.speculative == ((4, CERTIFIED),)  # 2, 3 and 5 were looked at, known: never read
    assert ahead.read == ((0, CERTIFIED), (1, CERTIFIED))
    assert replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT).read == ahead.read
    cert[1] = R
    later = replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT, lookahead=6)
    assert set(ahead.read) <= set(later.read) and later.read == tuple((i, CERTIFIED) for i in range(5))
    cert[4] = D
    done = replay(8, full([]), lambda i: cert.get(i, MISSING), single, BENT, lookahead=6)
    assert done.done and done.read == tuple((i, CERTIFIED) for i in range(6)) == done.merged
    fast = [R, R, R, J, J, S, S, S]
    state, asked = run_to_end(fast, fast)
    assert set(state.read) == {(i, FAST) for i in range(6)} | {(i, CERTIFIED) for i in asked}
    fast_ahead = replay(8, lambda i: fast[i] if i != 1 else MISSING, full(fast), PLAN, BENT, lookahead=6)
    assert fast_ahead.read == ((0, FAST), (1, FAST))  # the fast values 2.. were only looked at


def test_engine_scan_bounds():
    for bad in ({"kind": "double"}, {"fast_speed": 0.0}, {"fast_speed": float("nan")}, {"fast_speed": 3.0},
                {"margin": 0}, {"chunk": 33}, {"margin": 1.5}, {"recheck": ("success",)}, {"recheck": "jammed"}):
        with pytest.raises(ParameterError, match=next(iter(bad))):
            EngineScan(**bad)
