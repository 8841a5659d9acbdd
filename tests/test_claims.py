"""The claims of problem.md section 6 on synthetic workspaces whose verdicts are known by construction."""


import pytest

from compliant_grasp.models import ClosureReading, ContactSite, FingersOption, Link1Policy, Outcome, SweepGrid
from compliant_grasp.analysis.evaluation import claims
from compliant_grasp.analysis.evaluation.workspace import CellWorkspace, Workspace

GRID = SweepGrid()
PEAK = {0.1: 0.6, 0.5: 0.5, 0.9: 0.45}
CENTRE_PHI2 = {0.1: 30.0, 0.5: 40.0, 0.9: 45.0}
SLOPE_PHI2 = {0.1: 0.0002, 0.5: 0.001, 0.9: 0.002}
SLOPE_PHI1 = {0.1: 0.0003, 1.0: 0.0008, 10.0: 0.002}


def paper_like(p1, p2, k, r, peak=PEAK, centre=CENTRE_PHI2, slope2=SLOPE_PHI2, slope1=SLOPE_PHI1, beyond=None):
    """A workspace shaped as the paper describes it: one peak per radius, broader in phi1 at low k1/k2."""
    value = peak[r] - slope2[r] * abs(p2 - centre[r]) - slope1[k] * (r / 0.9) * abs(p1 - 25.0)
    value = max(0.0, round(value, 2))
    in_tip = 25 < p1 < 45 and 25 < p2 < 65
    if beyond is not None:
        outcome = beyond(p1, p2, k, r)
    elif in_tip:
        outcome = Outcome.DEFLECTION_LIMIT if k == 10.0 else Outcome.INCOMPLETE_CLOSURE
    else:
        outcome = Outcome.DEFLECTION_LIMIT if p1 < 15 else Outcome.INCOMPLETE_CLOSURE
    first = ContactSite.TIP if in_tip else ContactSite.LINK2
    return CellWorkspace(value or None, outcome, value + 0.01, first, True)


def make_ws(**overrides):
    cells = {(d.phi1_deg, d.phi2_deg, d.k_ratio, r): paper_like(d.phi1_deg, d.phi2_deg, d.k_ratio, r, **overrides)
             for d in GRID.designs() for r in GRID.radii}
    return Workspace("synthetic", Link1Policy.PUSH, ClosureReading(None), FingersOption.INDEPENDENT, GRID, cells)


def test_every_claim_holds_on_the_paper_like_workspace():
    results = {c.id: c for c in claims.evaluate(make_ws())}
    assert len(results) == 9
    for c in results.values():
        assert c.verdict is True, (c.id, c.numbers)
    assert results["contour_below_max"].numbers["0.1"]["contour_below"] == pytest.approx(0.40, abs=1e-12)
    assert results["contour_below_max"].numbers["0.1"]["drop_percent"] == pytest.approx(100 * 0.05 / 0.45, abs=1e-9)


def _by(ws, cid):
    return next(c for c in claims.evaluate(ws) if c.id == cid)


@pytest.mark.parametrize("cid, overrides", [
    ("max_independent_of_k", None),
    ("phi1_breadth", {"slope1": {0.1: 0.002, 1.0: 0.0008, 10.0: 0.0003}}),
    ("region_shrinks_moves", {"centre": {0.1: 60.0, 0.5: 45.0, 0.9: 30.0}}),
    ("contour_below_max", {"peak": {0.1: 0.6, 0.5: 0.5, 0.9: 0.55}}),
    ("figure5_examples", {"beyond": lambda p1, p2, k, r: Outcome.INCOMPLETE_CLOSURE}),
    ("failure_modes_vs_k", {"beyond": lambda p1, p2, k, r: Outcome.INCOMPLETE_CLOSURE if p1 >= 15 else Outcome.DEFLECTION_LIMIT}),
    ("best_fail_incomplete", {"beyond": lambda p1, p2, k, r: Outcome.DEFLECTION_LIMIT}),
    ("small_insensitive", {"slope2": {0.1: 0.01, 0.5: 0.001, 0.9: 0.002}}),
    ("near_optimum", {"centre": {0.1: 30.0, 0.5: 40.0, 0.9: 65.0}}),
])
def test_each_claim_fails_when_its_feature_is_removed(cid, overrides):
    if overrides is None:
        # a k-dependent maximum: the stiff panel peaks 0.05 lower at every radius
        ws = make_ws()
        cells = {c: (CellWorkspace(round(w.value - 0.05, 2), w.outcome_beyond, w.xc_beyond, w.first_contact_beyond, True)
                     if c[2] == 10.0 else w) for c, w in ws.cells.items()}
        ws = Workspace(ws.backend, ws.policy, ws.reading, ws.fingers, ws.grid, cells)
    else:
        ws = make_ws(**overrides)
    assert _by(ws, cid).verdict is False


def test_claims_need_their_panels():
    grid = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,))
    cells = {(d.phi1_deg, d.phi2_deg, d.k_ratio, 0.5): CellWorkspace(0.3, Outcome.RELEASED, 0.31, ContactSite.TIP, True)
             for d in grid.designs()}
    ws = Workspace("synthetic", Link1Policy.PUSH, ClosureReading(None), FingersOption.INDEPENDENT, grid, cells)
    assert all(c.verdict is None and c.verdict_text == "not evaluable" for c in claims.evaluate(ws))


def test_optimum_region_is_the_band_below_the_maximum():
    ws = make_ws()
    region = claims.optimum_region(ws, 10.0, 0.9)
    best = ws.maximum(10.0, 0.9)[0]
    assert best == pytest.approx(0.45, abs=1e-12)
    panel = ws.panel(10.0, 0.9)
    assert region and all(panel[d].value >= best - claims.OPTIMUM_BAND - 1e-9 for d in region)
    assert all(panel[d].value < best - claims.OPTIMUM_BAND - 1e-9 for d in panel if d not in region)


def test_a_claim_on_designs_off_the_grid_says_why_it_is_not_evaluable():
    """On a 15-deg grid the paper's named designs 10/25, 25/40 and 25/45 are no grid designs."""
    quick = SweepGrid(phi_step_deg=15.0, xc_step=0.05)
    cells = {(d.phi1_deg, d.phi2_deg, d.k_ratio, r): paper_like(d.phi1_deg, d.phi2_deg, d.k_ratio, r)
             for d in quick.designs() for r in quick.radii}
    ws = Workspace("synthetic", Link1Policy.PUSH, ClosureReading(None), FingersOption.INDEPENDENT, quick, cells)
    fig5, near = _by(ws, "figure5_examples"), _by(ws, "near_optimum")
    assert fig5.verdict is None and fig5.detail == "(10, 25) and (25, 40) not on this grid (phi step 15 deg)"
    assert near.verdict is None and near.detail == "(25, 45) not on this grid (phi step 15 deg)"
