"""The engine push: endings, link-1 policies, health errors, batch vs plain loop."""

import math
import os

import numpy as np
import pytest

from compliant_grasp.models import (
    FACE_GAP_MAX, ContactSite, EngineOptions, Ending, FingerDesign, GraspObject, Outcome, ParameterError, Scenario,
    Status, SweepGrid, TrialQueue,
)
from compliant_grasp import sim
from compliant_grasp.analysis.runs import engine_runner, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.sim.driver import run_trials

ENGINE = EngineOptions()


def test_actuate_closes_link2_onto_the_object():
    """First contact on link 1 with 'actuate': the base stops, joint 2 turns inward until link 2 touches."""
    design, obj = FingerDesign(45, 45, 1.0), GraspObject(0.1, 0.3)
    result = sim.run_trial(design, obj, Scenario(link1_policy="actuate"), options=ENGINE)
    right = result.right
    assert right.first_contact is ContactSite.LINK1
    assert right.ending is Ending.TWO_POINT
    assert right.theta2 > math.radians(45)  # closed inward
    assert {c.site for c in right.contacts} == {ContactSite.LINK1, ContactSite.LINK2}
    assert "actuate" in {s.value for s in right.path.state}
    # the base stopped: the travel after first contact is a small fraction of the radius
    assert right.travel < 0.02


def test_push_policy_on_link1_reaches_the_deflection_limit():
    """Same trial with 'push': link 1 deflects (th2 stays 0) until it lies on the face.

    The push ends at a1 <= limit_tol or when the object meets the face, whichever
    comes first; here the object (r = 0.1, on link 1 at x = 0.3) meets the face
    when link 1 is within 0.1 deg of it (0.3 l x 0.1 deg = 5e-4 l < eps).
    """
    design, obj = FingerDesign(45, 45, 1.0), GraspObject(0.1, 0.3)
    right = sim.run_trial(design, obj, Scenario(), options=ENGINE).right
    assert right.ending is Ending.DEFLECTION_LIMIT
    assert -ENGINE.limit_tol <= design.phi1 + right.theta1 < math.radians(0.1)
    assert abs(right.theta2) < math.radians(0.1)


def test_deliberately_unstable_setting_is_an_error_not_an_outcome():
    # an undamped joint barely inside the time-step rule (sqrt(2e-6) s > timestep / 2) against a stiff contact:
    # EngineOptions accepts it, and the driver's own checks make the unstable push an error
    unstable = EngineOptions(joint_inertia=2e-6, joint_damping=0.0)
    result = sim.run_trial(FingerDesign(25, 45, 1.0), GraspObject(0.9, 0.4), Scenario(), options=unstable)
    assert result.status is Status.ERROR
    assert result.outcome is None
    assert any(why in result.message for why in ("warning", "penetration", "non-finite", "max_joint_speed"))


def test_geometry_prunes_pushes_that_cannot_touch():
    result = sim.run_trial(FingerDesign(25, 45, 1.0), GraspObject(0.1, 2.5), Scenario(), options=ENGINE)
    assert result.outcome is Outcome.NO_CONTACT
    assert len(result.right.path) == 0 and len(result.left.path) == 0


def test_left_finger_is_the_mirrored_right_finger():
    design = FingerDesign(25, 45, 1.0)
    a = sim.run_trial(design, GraspObject(0.5, 0.3), Scenario(), options=ENGINE)
    b = sim.run_trial(design, GraspObject(0.5, -0.3), Scenario(), options=ENGINE)
    assert a.left.ending is b.right.ending and a.left.travel == b.right.travel
    for ca, cb in zip(a.left.contacts, b.right.contacts):
        assert ca.x == -cb.x and ca.y == cb.y and ca.beta_rad == cb.beta_rad


SPECS = [(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario())
         for p1, p2, k, r, xc in ((25, 45, 0.1, 0.9, 0.4), (10, 25, 1.0, 0.5, 0.2), (45, 45, 1.0, 0.1, 0.3),
                                  (30, 30, 10.0, 0.5, 0.6))]


def _by_key(groups):
    return {(t.design, t.obj): t for g in groups for t in g}


def _same(a, b):
    for f in ("right", "left"):
        fa, fb = getattr(a, f), getattr(b, f)
        assert (fa.ending, fa.status, fa.message, fa.first_contact) == (fb.ending, fb.status, fb.message, fb.first_contact)
        assert (fa.travel, fa.theta1, fa.theta2, fa.contacts) == (fb.travel, fb.theta1, fb.theta2, fb.contacts)
        for name in ("y", "th1", "th2", "px", "py", "fn", "ft"):
            np.testing.assert_array_equal(getattr(fa.path, name), getattr(fb.path, name))
        assert fa.path.state == fb.path.state


@pytest.mark.parametrize("nthread", [1, 2])
def test_batch_equals_one_by_one_bit_for_bit(nthread):
    """The batch (all trials at once, small chunks too) equals a plain mj_step loop per push, exactly."""
    plain = _by_key(run_trials(SPECS, ENGINE, plain=True))
    batched = _by_key(run_trials(SPECS, ENGINE, nthread=nthread))
    chunked = _by_key(run_trials(SPECS, ENGINE, nthread=nthread, max_sims=3))  # slots reused
    serial = _by_key(run_trials(SPECS, ENGINE, nthread=nthread, max_sims=1))  # one slot for every push
    for key, ref in plain.items():
        _same(batched[key], ref)
        _same(chunked[key], ref)
        _same(serial[key], ref)


def test_bench_replay_steps_exactly_the_sweeps_substeps():
    """The bench's raw figure (a) replays each push of (b) for the substeps it took, refills included."""
    from compliant_grasp.sim.bench import bench_specs, replay_steps
    from compliant_grasp.sim.driver import _pushes_of

    specs = bench_specs()[::75]
    stats: dict = {"push_steps": {}}
    for _ in run_trials(specs, ENGINE, 1, max_sims=4, stats=stats):
        pass
    pushes = [p for t, spec in enumerate(specs) for p in _pushes_of(t, spec, ENGINE)[0]]
    steps = [stats["push_steps"][p.trial, p.finger] for p in pushes]
    assert len(pushes) > 4 and sum(steps) == stats["steps"]
    total, seconds = replay_steps(pushes, steps, ENGINE, 1, max_sims=4)
    assert total == stats["steps"] and seconds > 0


def test_bench_repeats_a_and_b_and_reports_their_medians():
    from compliant_grasp.sim.bench import bench, bench_specs

    out = bench(ENGINE, nthread=1, specs=bench_specs()[::150], repeats=2)
    assert out["repeats"] == 2 and out["replayed_steps_equal_sweep_steps"]
    for name in ("raw_batch_steps_per_s", "sweep_steps_per_s"):
        assert out[name] == pytest.approx(np.median(out[f"{name}_per_repeat"]))
    assert out["sweep_over_raw"] == pytest.approx(np.median(out["sweep_over_raw_per_repeat"]))
    assert out["sweep_over_raw_per_repeat"] == pytest.approx(
        [b / a for a, b in zip(out["raw_batch_steps_per_s_per_repeat"], out["sweep_steps_per_s_per_repeat"])])
    with pytest.raises(ParameterError, match="repeats"):
        bench(ENGINE, specs=bench_specs()[:1], repeats=0)


def test_every_engine_ending_carries_the_message_of_its_code():
    """One table gives each EngineEnding its outcome and text; every push's message comes from it."""
    from compliant_grasp.sim.endings import ENDING_MESSAGES, EngineEnding

    assert set(ENDING_MESSAGES) == set(EngineEnding)
    assert len({text for _, text in ENDING_MESSAGES.values()}) == len(EngineEnding)
    texts = {text.split("=")[0] for _, text in ENDING_MESSAGES.values()}
    specs = SPECS + [(FingerDesign(25, 45, 1.0), GraspObject(0.1, 2.5), Scenario())]
    for group in run_trials(specs, ENGINE):
        for t in group:
            for f in (t.right, t.left):
                assert f.status is Status.OK and f.message.split("=")[0] in texts
                assert ENDING_MESSAGES[next(c for c in EngineEnding if ENDING_MESSAGES[c][1].split("=")[0]
                                            == f.message.split("=")[0])][0] is f.ending


def test_a_jam_away_from_the_face_stays_jammed():
    """30/15, k1/k2 10, r/l 0.9, xc 1.1: link 2 bent back against the object far from the face; the drive
    saturates with the contact on link 2, not link 1 at the base: jammed, as in the analytic solver."""
    from compliant_grasp.analysis.solver import run_trial as analytic_trial

    design, obj = FingerDesign(30, 15, 10.0), GraspObject(0.9, 1.1)
    engine = sim.run_trial(design, obj, Scenario(), options=ENGINE).right
    assert engine.ending is Ending.JAMMED and engine.message.startswith("jammed: the base drive reached jam_force")
    assert [c.site for c in engine.contacts] == [ContactSite.LINK2]
    assert engine.end_yc - obj.r > FACE_GAP_MAX  # the object is not at the face
    assert analytic_trial(design, obj, Scenario()).right.ending is Ending.JAMMED


def test_a_trial_still_in_the_queue_can_be_withdrawn():
    """The driver takes a queued trial only when a free batch slot can run it, so a consumer can still withdraw
    the trials it no longer wants: those never run, and the ones taken before run as usual."""
    # link 1 on the face, the object on link 2: each push ends at the deflection limit within a few steps
    design, scenario = FingerDesign(0, 45, 1.0), Scenario()
    xcs, slots = [1.2 + 0.02 * i for i in range(20)], 4
    queue = TrialQueue()
    tickets = [queue.put((design, GraspObject(0.1, x), scenario)) for x in xcs]
    got, withdrawn = [], []
    for group in run_trials(queue, ENGINE, max_sims=slots):
        got += [t.obj.xc for t in group]
        if not withdrawn:
            withdrawn = [t.spec[1].xc for t in tickets if queue.withdraw(t)]
    assert len(withdrawn) == len(xcs) - slots  # one push each: the first result comes back from the first slots
    assert sorted(got + withdrawn) == xcs
    assert not set(got) & set(withdrawn)
    assert len(queue) == 0 and queue.take() is None


def test_the_substeps_counted_are_the_pushes_substeps_and_fit_the_batch():
    """stats['steps'] is the sum of every push's substeps; stats['capacity'] counts what a full batch would
    have stepped in the same control steps, so it bounds the steps; a sweep's summary reports both."""
    design, scenario = FingerDesign(0, 45, 1.0), Scenario()
    specs = [(design, GraspObject(0.1, 1.2 + 0.05 * i), scenario) for i in range(6)]
    stats: dict = {"push_steps": {}}
    for _ in run_trials(specs, ENGINE, 1, max_sims=4, stats=stats):
        pass
    assert stats["steps"] == sum(stats["push_steps"].values()) > 0
    assert stats["steps"] <= stats["capacity"] and stats["capacity"] % (4 * ENGINE.check_every) == 0

    runner = engine_runner(chunk=2)
    with ResultStore(":memory:") as store:
        summary = run_sweep(SweepGrid(45.0, (1.0,), (0.1,), 2.0, 0.25), runner, store, stream=open(os.devnull, "w"),
                            only=[(0.0, 45.0, 1.0, 0.1)])
    assert summary.substeps == runner.stats["steps"] > 0
    assert 0 < summary.batch_full <= 1 and f"{summary.substeps:.3g} substeps" in summary.line()
