"""The critical-friction test and the strength correlation, on hand-made records with known answers."""

import math

import pytest

from compliant_grasp.analysis.evaluation.grasp_friction import (
    critical_friction_cases, score_critical_friction, strength_correlation,
)
from compliant_grasp.models import Finger

from grasp_records import contact, failed, record, wedge


def _sample():
    return [
        wedge(30.0),  # mu* = cot 30 = 1.732: in [0.05, 2]
        wedge(80.0),  # mu* = cot 80 = 0.176
        wedge(10.0, verdict="none"),  # mu* = cot 10 = 5.67: beyond 2
        record([contact(Finger.RIGHT, 0.0), contact(Finger.RIGHT, 120.0), contact(Finger.LEFT, 120.0)]),  # mu* ~ 0
        failed(),
    ]


def test_cases_are_the_grasps_with_mu_star_in_range():
    cases = critical_friction_cases(_sample())
    assert [c.index for c in cases] == [0, 1]
    for c, alpha in zip(cases, (30.0, 80.0)):
        exact = 1.0 / math.tan(math.radians(alpha))
        assert c.mu_star == pytest.approx(exact, rel=1e-6)
        assert (c.mu_low, c.mu_high) == pytest.approx((0.8 * c.mu_star, 1.25 * c.mu_star), rel=1e-12)


def test_scores_count_each_failure_by_its_side():
    cases = critical_friction_cases(_sample())
    s = score_critical_friction(cases, [False, True], [True, True])
    assert (s.scored, s.passed, s.errors, s.causes) == (2, 1, 0, {"held_below": 1})
    s = score_critical_friction(cases, [False, False], [False, None])
    assert (s.scored, s.passed, s.errors, s.causes) == (1, 0, 1, {"let_go_above": 1})
    assert s.to_json()["failures"][0]["cause"] == "let_go_above"


def test_scores_read_a_hold_result_force_test():
    base = _sample()[0].hold  # held in every direction with friction
    let_go = wedge(30.0, verdict="none").hold
    s = score_critical_friction(critical_friction_cases(_sample())[:1], [let_go], [base])
    assert s.passed == 1 and s.share == 1.0


def test_scores_need_one_hold_per_case():
    with pytest.raises(ValueError, match="one hold per case"):
        score_critical_friction(critical_friction_cases(_sample()), [True], [True, True])


def test_strength_ranks_like_ferrari_canny():
    """Wedges at mu = 2: the epsilon grows with alpha (0.17 at 40 deg to 0.69 at 80 deg); strengths
    given in the same order rank perfectly, reversed perfectly against, and inf ranks first."""
    alphas = (40.0, 50.0, 60.0, 70.0, 80.0)
    same = [wedge(a, strength=s) for a, s in zip(alphas, (0.3, 0.5, 1.2, 2.0, math.inf))]
    c = strength_correlation(same + [failed()])
    assert (c.n, c.held_to_max) == (5, 1) and c.rho == pytest.approx(1.0)
    reverse = [wedge(a, strength=s) for a, s in zip(alphas, (3.0, 2.0, 1.0, 0.5, 0.1))]
    assert strength_correlation(reverse, "force_ball").rho == pytest.approx(-1.0)
    assert math.isnan(strength_correlation(same[:2]).rho)
    with pytest.raises(ValueError, match="metric"):
        strength_correlation(same, "epsilon")
