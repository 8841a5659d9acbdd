"""Confusion matrix and (xc)max agreement on a hand-made table of two backends."""

import math

import pytest

from compliant_grasp.models import (
    ClosureReading, ContactPoint, ContactSite, Ending, Finger, FingerDesign, FingerResult, GraspObject,
    Link1Policy, Scenario, SweepGrid, xc_scan,
)
from compliant_grasp.analysis.evaluation.compare import confusion, non_degenerate, xc_max_agreement
from compliant_grasp.analysis.store import StoredTrial
from compliant_grasp.analysis.evaluation.workspace import Scans, workspace

GRID = SweepGrid(phi_step_deg=90.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.1)
NONE = FingerResult(Finger.LEFT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())


def _finger(ending: str) -> FingerResult:
    if ending in ("success", "incomplete_closure"):
        beta2 = math.radians(120 if ending == "success" else 70)
        contacts = (ContactPoint(ContactSite.LINK1, 0, 0, math.radians(30)), ContactPoint(ContactSite.TIP, 0, 0, beta2))
        return FingerResult(Finger.RIGHT, Ending.TWO_POINT, ContactSite.TIP, 1.0, 0.2, -0.1, -0.2, contacts)
    if ending == "no_contact":
        return FingerResult(Finger.RIGHT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())
    return FingerResult(Finger.RIGHT, Ending(ending), ContactSite.TIP, 1.0, 0.2, -0.1, -0.2, ())


def _scans(backend, table):
    """table: design (phi1, phi2) -> outcomes from the outermost xc of its scan inwards."""
    cells = {}
    for (p1, p2), outcomes in table.items():
        design = FingerDesign(p1, p2, 1.0)
        xcs = xc_scan(design, 0.5, GRID.xc_step)
        trials = {}
        for xc, o in zip(xcs, outcomes):
            obj = GraspObject(0.5, float(xc))
            trials[round(float(xc), 9)] = StoredTrial(f"{backend}{p1}{p2}{xc}", backend, design, obj, Scenario(),
                                                      "", "0", _finger(o), NONE)
        cells[(p1, p2, 1.0, 0.5)] = trials
    return Scans(backend, Link1Policy.PUSH, "", GRID, cells)


EQ = ClosureReading(90.0)
# Scans from outside in; (0,0) has 26 values at step 0.1 with r = 0.5 (reach 2), (0,90) 16, (90,0) 6.
A = {(0.0, 0.0): ["no_contact"] * 4 + ["released", "incomplete_closure", "success"],
     (0.0, 90.0): ["released", "released", "success"],
     (90.0, 0.0): ["deflection_limit"] * 6}
B = {(0.0, 0.0): ["no_contact"] * 4 + ["released", "success"],
     (0.0, 90.0): ["released", "deflection_limit", "deflection_limit", "success"],
     (90.0, 0.0): ["deflection_limit"] * 6}


def test_confusion_matrix_counts_matched_trials():
    c = confusion(_scans("analytic", A), _scans("engine", B), EQ)
    # matched: 6 of (0,0), 3 of (0,90), 6 of (90,0)
    assert c.total == 15
    assert c.counts["no_contact"]["no_contact"] == 4
    assert c.counts["released"]["released"] == 1 + 1
    assert c.counts["incomplete_closure"]["success"] == 1
    assert c.counts["released"]["deflection_limit"] == 1
    assert c.counts["success"]["deflection_limit"] == 1
    assert c.counts["deflection_limit"]["deflection_limit"] == 6
    assert c.agreeing == 12 and c.agreement == pytest.approx(12 / 15, abs=1e-12)


def test_confusion_matrix_follows_the_reading():
    # under two_point every two-point contact succeeds: the (0,0) pair at the 6th value agrees
    c = confusion(_scans("analytic", A), _scans("engine", B), ClosureReading(None))
    assert c.counts["incomplete_closure"]["success"] == 0 and c.counts["success"]["success"] == 1
    assert c.agreeing == 13


def test_xc_max_agreement_and_largest_disagreements():
    wa, wb = workspace(_scans("analytic", A), EQ), workspace(_scans("engine", B), EQ)
    xa = {c[:2]: w.xc_max for c, w in wa.cells.items()}
    xb = {c[:2]: w.xc_max for c, w in wb.cells.items()}
    assert xa[(0.0, 0.0)] == pytest.approx(1.9, abs=1e-9) and xb[(0.0, 0.0)] == pytest.approx(2.0, abs=1e-9)
    assert xa[(0.0, 90.0)] == pytest.approx(1.3, abs=1e-9) and xb[(0.0, 90.0)] == pytest.approx(1.2, abs=1e-9)
    assert wa.cells[(0.0, 0.0, 1.0, 0.5)].outcome_beyond.value == "incomplete_closure"
    assert wb.cells[(0.0, 0.0, 1.0, 0.5)].outcome_beyond.value == "released"
    assert xa[(90.0, 0.0)] is None and xb[(90.0, 0.0)] is None
    assert wa.cells[(90.0, 0.0, 1.0, 0.5)].outcome_beyond.value == "deflection_limit"
    agree = xc_max_agreement(wa, wb)
    # differences: (0,0) 0.1, (0,90) 0.1, (90,0) 0 -> one design of three within 0.01 and 0.02
    assert agree.designs == 3 and agree.within_001 == 1 and agree.within_002 == 1
    assert agree.share_002 == pytest.approx(1 / 3, abs=1e-12)
    assert [d.difference for d in agree.largest] == pytest.approx([0.1, 0.1], abs=1e-9)
    assert {d.outcome_beyond for d in agree.largest} == {("incomplete_closure", "released"),
                                                           ("released", "deflection_limit")}


def test_identical_scans_agree():
    near = dict(B)
    near[(0.0, 90.0)] = ["released", "released", "deflection_limit", "success"]  # 0.1 apart -> still out
    near[(0.0, 0.0)] = ["no_contact"] * 4 + ["released", "incomplete_closure", "success"]  # equal
    agree = xc_max_agreement(workspace(_scans("analytic", A), EQ), workspace(_scans("engine", near), EQ))
    assert agree.within_001 == 2 and agree.within_002 == 2


def test_incomplete_scans_are_not_compared():
    short = dict(B)
    short[(0.0, 90.0)] = ["released"]  # stops before any success: (xc)max unknown
    agree = xc_max_agreement(workspace(_scans("analytic", A), EQ), workspace(_scans("engine", short), EQ))
    assert agree.designs == 2


def test_keep_restricts_both_figures_to_the_cells_it_accepts():
    not_straight_base = lambda cell: cell[:2] != (0.0, 0.0)  # noqa: E731
    c = confusion(_scans("analytic", A), _scans("engine", B), EQ, keep=not_straight_base)
    assert c.total == 15 - 6 and c.agreeing == 12 - 5  # (0,0) had 6 matched trials, 5 agreeing
    wa, wb = workspace(_scans("analytic", A), EQ), workspace(_scans("engine", B), EQ)
    agree = xc_max_agreement(wa, wb, keep=not_straight_base)
    assert agree.designs == 2 and agree.within_002 == 1


def test_every_cell_on_a_degenerate_edge_is_left_out():
    assert not any(non_degenerate(cell) for cell in _scans("analytic", A).cells)
    assert non_degenerate((25.0, 45.0, 0.1, 0.9))
    wa, wb = workspace(_scans("analytic", A), EQ), workspace(_scans("engine", B), EQ)
    assert xc_max_agreement(wa, wb, keep=non_degenerate).designs == 0
