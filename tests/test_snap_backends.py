"""The issue's example in both backends: where the analytic push used to stop jammed, both fingers snap and the push
goes on to the same outcome (the travels of the two snaps are reported by the report's snap section, not forced)."""

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.models import FingerDesign, GraspObject, JamRule, Outcome, Scenario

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
