"""Engine-setting sensitivity: the settings grid, the tip creep measure, the Pareto front and the rule, a tiny run."""

import math

import numpy as np
import pytest

from compliant_grasp.analysis.studies.sensitivity import (
    FACTORS, CostBook, SettingResult, Subset, creep, pareto, recommend, sensitivity, settings,
)
from compliant_grasp.analysis.studies.engine_settings import refused_settings
from compliant_grasp.analysis.solver.trials import run_trial
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import (
    ContactState, EngineOptions, FingerDesign, FingerPath, GraspObject, ParameterError, Scenario,
)


def test_oat_varies_one_factor_at_a_time():
    base, *rest = settings("oat")
    assert base.name == "baseline" and base.engine == EngineOptions() and base.push_speed == Scenario().push_speed
    refused = refused_settings("oat")
    assert len(rest) + len(refused) == sum(len(set(v) | {base.factors()[k]}) - 1 for k, v in FACTORS.items())
    assert len({s.name for s in rest} | {n for n, _ in refused}) == len(rest) + len(refused)
    for s in rest:
        changed = [k for k, v in s.factors().items() if v != base.factors()[k]]
        assert changed == [s.name.split("=")[0]]


def test_settings_the_time_step_cannot_resolve_are_refused_with_the_reason():
    """timestep 0.01 s is below two contact time constants (solref 0.01 s); euler integrates the base drive's
    gain explicitly, which its 0.001 s response time cannot survive at 0.0025 s (problem.md section 7.7)."""
    refused = dict(refused_settings("oat"))
    assert set(refused) == {"timestep=0.01", "integrator=euler"}
    assert "solref" in refused["timestep=0.01"] and "drive_response" in refused["integrator=euler"]


def test_factorial_is_the_full_product():
    assert len(settings("factorial")) + len(refused_settings("factorial")) == math.prod(len(v) for v in FACTORS.values())
    with pytest.raises(ParameterError, match="oat, factorial"):
        settings("latin")


def _stick_trial():
    t = run_trial(FingerDesign(35, 45, 0.1), GraspObject(0.9, 1.85), Scenario())
    assert ContactState.TIP_STICK in t.right.path.state
    return t


def test_analytic_sticking_tip_does_not_creep():
    # the analytic sticking path holds the tip on one material point of the fixed object
    t = _stick_trial()
    c = creep(t, t)
    assert c["interval"][1] - c["interval"][0] > 0.1
    assert c["creep"] == pytest.approx(0.0, abs=1e-6)
    assert c["path_gap_deg"] == pytest.approx(0.0, abs=1e-9)


def test_frozen_finger_creeps_by_the_travel():
    # a finger that never deflects is carried by the base: its tip moves by the travel in the world
    t = _stick_trial()
    p = t.right.path
    frozen = FingerPath(p.y, np.zeros(len(p)), np.zeros(len(p)), p.state, p.px, p.py, p.fn, p.ft)
    e = type(t)(t.backend, t.design, t.obj, t.scenario, type(t.right)(**{**t.right.__dict__, "path": frozen}), t.left)
    c = creep(t, e)
    assert c["creep"] == pytest.approx(c["interval"][1] - c["interval"][0], rel=1e-9)


def _result(name, agreement, worst, steps, trials=100_000, errors=0):
    return SettingResult(name, {}, trials, agreement, worst / 2, worst, 0, errors, None, None, None, None, None,
                         steps, 0.1)


def test_pareto_front_and_recommendation():
    rs = [_result("a", 0.95, 0.02, 3000), _result("b", 0.945, 0.02, 1000), _result("c", 0.90, 0.01, 500),
          _result("d", 0.90, 0.05, 2000), _result("e", 0.96, 0.01, 4000, errors=3)]
    assert sorted(pareto(rs)) == ["a", "b", "c", "e"]  # d is beaten by b (better agreement, cheaper)
    name, why = recommend(rs)
    # e has engine errors; within 0.01 of the best agreement (0.95, 2 standard errors 0.0014 over 1e5 trials): a, b;
    # worst error within 0.01 of the best worst (0.01): a, b, c
    assert name == "b" and "1000 substeps" in why


def test_a_creeping_tip_is_not_recommended():
    cheap = SettingResult("cheap", {}, 100_000, 0.95, 0.01, 0.02, 0, 0, 0.2, 0.3, 40.0, None, None, 500, 0.1)
    assert recommend([cheap, _result("a", 0.95, 0.02, 3000)])[0] == "a"


def test_recommendation_slack_grows_for_a_small_subset():
    # over 100 trials two standard errors of 0.95 are 0.044: c (0.92) is as good as a within the noise
    rs = [_result("a", 0.95, 0.02, 3000, trials=100), _result("c", 0.92, 0.02, 500, trials=100)]
    assert recommend(rs)[0] == "c"
    assert recommend([_result("a", 0.95, 0.02, 3000), _result("c", 0.92, 0.02, 500)])[0] == "a"


def test_cost_book_accumulates_in_the_store_file(tmp_path):
    s = settings("oat")[0]
    with ResultStore(tmp_path / "s.sqlite") as store:
        book = CostBook(store)
        book.add(s, 4, 1000, 0.5)
        book.add(s, 2, 500, 0.25)
        book.close()
        assert CostBook(store).get(s) == (6, 1500, 0.75)
    with ResultStore(":memory:") as mem:
        book = CostBook(mem)
        book.add(s, 1, 10, 0.1)
        assert book.get(s) == (1, 10, 0.1)


def test_tiny_sensitivity_run_is_incremental(tmp_path):
    sub = Subset("tiny", ((25.0, 45.0),), (0.1,), (0.9,), window=0.05, creep_cases=1)
    path = tmp_path / "s.sqlite"
    with ResultStore(path) as store:
        first = sensitivity(store, sub, only_settings=["baseline", "timestep=0.005"], stream=open("/dev/null", "w"))
        n = store.count("engine")
        again = sensitivity(store, sub, only_settings=["baseline", "timestep=0.005"], stream=open("/dev/null", "w"))
        assert store.count("engine") == n  # the rerun solved nothing new
    assert [r.name for r in first.results] == ["baseline", "timestep=0.005"]
    for a, b in zip(first.results, again.results):
        assert (a.trials, a.agreement, a.xc_error_worst) == (b.trials, b.agreement, b.xc_error_worst)
        assert a.steps_per_trial == b.steps_per_trial  # cost read back from the book, not remeasured
        assert a.trials >= 1 and 0.0 <= a.agreement <= 1.0 and a.steps_per_trial > 0
    assert first.recommended in {"baseline", "timestep=0.005"}
