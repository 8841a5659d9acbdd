"""The issue's example in both backends: where the analytic push used to stop jammed, both fingers snap and the push
goes on to the same outcome (the travels of the two snaps are reported by the report's snap section, not forced)."""

import math

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.analysis.evaluation import SNAP_CONFIG_TOL, settled_gap
from compliant_grasp.models import ContactState, FingerDesign, GraspObject, JamRule, Outcome, Scenario

EXAMPLE = (FingerDesign(50, 20, 0.1), GraspObject(0.9, 0.55))


def test_both_backends_snap_and_end_alike_where_the_stop_rule_jams():
    stop = solver.run_trial(*EXAMPLE, Scenario(jam_rule=JamRule.STOP))
    assert stop.outcome is Outcome.JAMMED
    jam_travel = stop.right.travel
    analytic = solver.run_trial(*EXAMPLE, Scenario())
    engine = sim.run_trial(*EXAMPLE, Scenario())
    assert analytic.right.snaps and analytic.right.snaps[0].travel == jam_travel
    assert engine.right.snaps, "the engine's finger springs back there too"
    assert analytic.outcome is engine.outcome is Outcome.SUCCESS


def test_the_engines_settled_snap_lands_where_the_analytic_jump_does():
    """50/20: the analytic tip rests on its cone's boundary and goes on sliding; the engine's finger, read once
    settled from its averaged forces, slides at the tip too, within the matching tolerance of the same rest."""
    (a,) = solver.run_trial(*EXAMPLE, Scenario()).right.snaps
    (e,) = sim.run_trial(*EXAMPLE, Scenario()).right.snaps
    assert a.landed is e.landed is ContactState.TIP_SLIDE
    assert settled_gap(a, e) <= SNAP_CONFIG_TOL
    # the analytic jump rests at its loss travel; the engine's finger settles while the push goes on
    assert a.settled_travel is None and a.rest_travel == a.travel
    assert e.travel < e.settled_travel < e.travel + 0.1
    assert math.degrees(abs(e.th2_after)) < 1.0  # link 2 back to straight, as the analytic -0.2 deg
