"""The continuous optimum: fine (xc)max brackets the workspace edge; refinement never loses; the sweet spot."""

import math

import pytest

from compliant_grasp.analysis.studies.optimum import (
    OptimumSettings, _around, _lattice, fine_xc_max, panel_optimum, sweet_spot, valid_design,
)
from compliant_grasp.analysis.solver.trials import run_trial
from compliant_grasp.models import FingerDesign, GraspObject, Outcome, ParameterError, Scenario

CHEAP = OptimumSettings(grid_step_deg=15.0, refine_steps_deg=(7.5,), seeds=2, xc_tol=1e-3, maxfev=12)


def test_fine_xc_max_brackets_the_edge():
    design, r, s = FingerDesign(25, 45, 0.1), 0.9, Scenario()
    scan, fine = fine_xc_max(design, r, s, xc_tol=1e-4)
    assert scan <= fine < scan + 0.01
    assert run_trial(design, GraspObject(r, fine), s).outcome is Outcome.SUCCESS
    # the bracket's outer end (within 1e-4 outside) fails
    assert run_trial(design, GraspObject(r, fine + 1.1e-4), s).outcome is not Outcome.SUCCESS


def test_lattices_hold_valid_designs_only():
    assert len(_lattice(5.0)) == 190
    near = _around([(0.0, 90.0)], 1.0, 2.0)
    assert all(valid_design(*d) for d in near) and (0.0, 90.0) in near and (2.0, 88.0) in near
    assert (1.0, 90.0) not in near and (0.0, 92.0) not in near


def test_sweet_spot_on_a_known_grid():
    # (xc)max falls by 0.01 per 5 deg of phi1 away from 25 on the row phi2 = 45, 0 elsewhere
    grid = {(p1, p2): (0.5 - 0.01 * abs(p1 - 25) / 5 if p2 == 45 else 0.0)
            for p1 in range(0, 50, 5) for p2 in (40, 45)}
    s = sweet_spot(grid, 5.0, phi2_opt=44.0)
    # within 10 %: 0.5 - 0.01 n >= 0.45, n <= 5 steps each side but phi1 >= 0: phi1 0 .. 45 on the row
    assert s.threshold == pytest.approx(0.45, abs=1e-12)
    assert s.designs == 10 and s.area_deg2 == pytest.approx(250.0)
    assert s.phi1_range == (0, 45) and s.phi2_range == (45, 45)
    assert s.phi1_span_at_phi2 == (45, 45)


def test_refinement_never_loses_and_stays_valid():
    p = panel_optimum(1.0, 0.5, settings=CHEAP)
    assert valid_design(*p.refined[:2]) and valid_design(*p.continuous[:2])
    assert p.refined[2] >= p.grid_best[0] - 1e-12
    assert p.continuous[2] >= p.refined[2] - 1e-12
    # the reported continuous value is that design's own fine (xc)max
    assert p.continuous[2] == pytest.approx(
        fine_xc_max(FingerDesign(p.continuous[0], p.continuous[1], 1.0), 0.5, Scenario(), xc_tol=1e-3)[1], abs=1e-12)
    assert 0 < p.sweet.designs <= len(_lattice(15.0))
    assert math.isfinite(p.paper[1])


def test_settings_are_validated():
    with pytest.raises(ParameterError, match="grid_step_deg"):
        OptimumSettings(grid_step_deg=7.0)
    with pytest.raises(ParameterError, match="refine_steps_deg"):
        OptimumSettings(refine_steps_deg=(1.0, 2.5))


def test_margin_keeps_the_search_off_the_degenerate_edges():
    s = OptimumSettings(grid_step_deg=15.0, refine_steps_deg=(7.5,), seeds=2, xc_tol=1e-3, maxfev=12, margin_deg=10.0)
    p = panel_optimum(1.0, 0.5, settings=s)
    assert p.grid_values and all(v[0] >= 10.0 and v[1] >= 10.0 for v in p.grid_values)
    for stage in (p.refined, p.continuous):
        assert stage[0] >= 10.0 - 1e-9 and stage[1] >= 10.0 - 1e-9 and valid_design(*stage[:2])
    with pytest.raises(ParameterError, match="margin_deg"):
        OptimumSettings(margin_deg=50.0)
