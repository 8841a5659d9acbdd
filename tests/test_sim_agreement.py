"""The engine against the analytic solver on clear-cut trials (the cross-check of the two backends).

Each trial was chosen from the analytic solver's results as far from any outcome
boundary: its analytic outcome is the same at xc - 0.05, xc - 0.03, xc, xc + 0.03
and xc + 0.05 (two_point reading, independent fingers), so a small engine error in
travel or angle cannot flip it. The comment on each names the mechanism it covers.
"""

import math

import numpy as np
import pytest

from compliant_grasp.analysis.solver import trials as solver
from compliant_grasp.models import EngineOptions, FingerDesign, GraspObject, Outcome, Scenario
from compliant_grasp.sim.driver import run_trials

CLEAR_CUT = (
    # (phi1, phi2, k1/k2, r, xc), analytic outcome: why it is clear-cut
    ((25, 45, 0.1, 0.9, 0.3), Outcome.SUCCESS),  # link-2 first contact, two-point at 0.33 l of travel
    ((25, 45, 0.1, 0.9, 0.5), Outcome.SUCCESS),  # tip first contact, slides onto link 2, two-point at 0.88 l
    ((25, 45, 0.1, 0.9, 0.1), Outcome.DEFLECTION_LIMIT),  # link-1 contact, link 1 folds to the face
    ((25, 45, 0.1, 0.9, 0.7), Outcome.DEFLECTION_LIMIT),  # tip contact held to the deflection limit
    ((10, 25, 1.0, 0.9, 0.7), Outcome.SUCCESS),  # link-2 contact, two-point after 0.09 l
    ((10, 25, 1.0, 0.5, 0.3), Outcome.DEFLECTION_LIMIT),  # link 1, phi1 = 10: limit after 0.06 l
    ((25, 40, 10.0, 0.9, 0.3), Outcome.SUCCESS),  # stiff base joint: link 2 deflects, two-point
    ((25, 40, 10.0, 0.5, 0.3), Outcome.DEFLECTION_LIMIT),  # stiff base joint, link-1 contact still folds
    ((45, 30, 1.0, 0.9, 0.1), Outcome.SUCCESS),  # tip first contact, two-point at 0.74 l
    ((60, 20, 1.0, 0.9, 0.3), Outcome.SUCCESS),  # decided by the left finger (right finger at -xc)
    ((60, 20, 1.0, 0.5, 0.5), Outcome.DEFLECTION_LIMIT),  # tip slides while link 2 turns back 89 deg
    ((5, 80, 1.0, 0.9, 0.5), Outcome.DEFLECTION_LIMIT),  # phi1 = 5: tip contact, limit after 0.17 l
)


@pytest.fixture(scope="module")
def engine_results():
    specs = [(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario()) for (p1, p2, k, r, xc), _ in CLEAR_CUT]
    return {(t.design, t.obj): t for group in run_trials(specs, EngineOptions()) for t in group}


@pytest.mark.parametrize("trial, expected", CLEAR_CUT, ids=lambda v: str(v))
def test_engine_outcome_equals_analytic_outcome_on_clear_cut_trials(engine_results, trial, expected):
    p1, p2, k, r, xc = trial
    design, obj = FingerDesign(p1, p2, k), GraspObject(r, xc)
    analytic = solver.run_trial(design, obj, Scenario())
    assert analytic.outcome is expected  # still clear-cut for the current solver
    engine = engine_results[(design, obj)]
    assert engine.outcome is expected, engine.message
    fa, fe = analytic.deciding, engine.deciding
    assert fe.finger is fa.finger
    # the same push: end of the push within 0.01 l of travel, base deflection within 1 deg
    assert abs(fe.travel - fa.travel) < 0.01
    assert abs(math.degrees(fe.theta1 - fa.theta1)) < 1.0


def test_engine_friction_has_the_analytic_sign_convention(engine_results):
    """ft > 0 along t = rot90(n), n from the object's centre to the contact (both backends).

    25/45/0.1, r 0.9, xc 0.3: link 2 slides over the object, and the analytic solver
    gives ft = -mu fn (friction on the finger towards its base); the engine's
    sliding contact must give the same sign and magnitude.
    """
    design, obj = FingerDesign(25, 45, 0.1), GraspObject(0.9, 0.3)
    analytic = solver.run_trial(design, obj, Scenario()).right.path
    engine = engine_results[(design, obj)].right.path
    sliding = [i for i, s in enumerate(analytic.state) if s.value == "link2_slide" and analytic.fn[i] > 1e-6]
    assert len(sliding) >= 10
    np.testing.assert_allclose(analytic.ft[sliding] / analytic.fn[sliding], -2.0, rtol=1e-9)
    pressed = engine.fn > 0
    ratio = engine.ft[pressed] / engine.fn[pressed]
    assert pressed.sum() >= 10
    assert abs(float(np.median(ratio)) + 2.0) < 0.05  # ft = -mu fn, mu = 2
