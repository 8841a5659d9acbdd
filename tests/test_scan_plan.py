"""The multi-fidelity scan's plan (models.scan_plan, problem.md section 7.8): what it certifies, and that the
scan it makes up depends on trial outcomes only, never on the order or the batches the trials ran in."""

import random

import pytest
from hypothesis import given, settings, strategies as st

from compliant_grasp.models import EngineScan, Outcome, ParameterError, replay, xc_max_from
from compliant_grasp.models.scan_plan import CERTIFIED, FAST, MISSING

S, R, J, D = Outcome.SUCCESS, Outcome.RELEASED, Outcome.JAMMED, Outcome.DEFLECTION_LIMIT
PLAN = EngineScan(margin=2, chunk=3)


def full(labels):
    return lambda i: labels[i]


def run_to_end(fast, certified, plan=PLAN):
    """Replay with every trial available; (replay, the certified values looked up)."""
    asked = set()

    def cert(i):
        asked.add(i)
        return certified[i]

    return replay(len(fast), full(fast), cert, plan), asked


def test_agreeing_speeds_certify_the_first_success_its_margin_and_each_outcome_change():
    fast = [R, R, R, J, J, S, S, S]
    state, asked = run_to_end(fast, fast)
    assert state.done and not state.missing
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


def test_fast_errors_are_certified_and_no_success_certifies_the_innermost_values():
    fast = [R, None, R, R, R, R]
    state, asked = run_to_end(fast, fast)
    assert 1 in asked and {3, 4, 5} <= asked and state.done
    assert len(state.merged) == 6  # no success: the whole scan


def test_nothing_certified_before_the_fast_scan_reaches_its_first_success():
    fast = [R, R, MISSING, S]
    state = replay(4, full(fast), lambda i: pytest.fail("certified asked early"), PLAN)
    assert state.fast_missing == 2 and not state.done


def test_a_partial_round_reports_what_it_lacks_and_only_the_earlier_rounds_in_the_merged_scan():
    fast = [R, R, R, J, J, S]
    cert = {3: J, 4: J}  # round 1 wants 2..5 (change 2|3, margin 3..5)
    state = replay(6, full(fast), lambda i: cert.get(i, MISSING), PLAN)
    assert state.missing == (2, 5) and not state.done
    assert all(src == FAST for _, src in state.merged)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from([S, R, J, D, None]), min_size=1, max_size=14),
       st.lists(st.sampled_from([S, R, J, D, None]), min_size=14, max_size=14),
       st.integers(0, 2 ** 31), st.integers(1, 4), st.integers(1, 5))
def test_the_scan_is_the_same_whatever_order_and_batches_the_trials_ran_in(fast, cert, seed, margin, chunk):
    """A sweep that runs each round's missing values in random partial batches (a kill, a resume) ends with the
    scan a sweep running whole rounds makes up, and never looks up a value the clean plan does not ask for."""
    plan = EngineScan(margin=margin, chunk=chunk)
    n = len(fast)
    cert = cert[:n]
    clean, clean_asked = run_to_end(fast, cert, plan)
    rng = random.Random(seed)
    stored: dict[int, object] = {}
    for _ in range(10 * n + 10):
        state = replay(n, full(fast), lambda i: stored.get(i, MISSING), plan)
        if state.done:
            break
        batch = [i for i in state.missing if rng.random() < 0.6] or [rng.choice(state.missing)]
        for i in batch:
            assert i in clean_asked, "a resumed sweep ran a value the clean plan never asks for"
            stored[i] = cert[i]
    assert state.done and state.merged == clean.merged


def test_engine_scan_bounds():
    for bad in ({"kind": "double"}, {"fast_speed": 0.0}, {"fast_speed": float("nan")}, {"fast_speed": 3.0},
                {"margin": 0}, {"chunk": 33}, {"margin": 1.5}):
        with pytest.raises(ParameterError, match=next(iter(bad))):
            EngineScan(**bad)
