"""The paper's sweep grid and the geometric pruning of the xc scan."""

import numpy as np
import pytest

from compliant_grasp.models import FingerDesign, Outcome, ParameterError, SweepGrid, xc_max_from, xc_scan
from compliant_grasp.models.geometry import right_finger_points


def test_paper_grid_has_190_designs_per_ratio():
    g = SweepGrid()
    assert len(g.angles()) == 190
    assert len(g.designs()) == 570
    assert all(p1 + p2 <= 90 for p1, p2 in g.angles())


def test_bad_grid_rejected():
    with pytest.raises(ParameterError, match="phi_step_deg"):
        SweepGrid(phi_step_deg=7)
    with pytest.raises(ParameterError, match="k_ratios"):
        SweepGrid(k_ratios=(0.1, -1))


def test_scan_starts_where_contact_becomes_possible():
    d = FingerDesign(25, 45)
    r = 0.9
    xs = xc_scan(d, r)
    _, tip = right_finger_points(d)
    reach = max(tip[0], np.cos(d.phi1))
    assert xs[0] <= reach + r < xs[0] + 0.01 + 1e-12
    assert xs[-1] == 0.0
    assert np.allclose(np.diff(xs), -0.01)
    assert np.all(np.abs(xs * 100 - np.round(xs * 100)) < 1e-9)


def test_xc_max_is_first_success_from_outside():
    xs = [0.5, 0.49, 0.48, 0.47]
    o = [Outcome.RELEASED, Outcome.INCOMPLETE_CLOSURE, Outcome.SUCCESS, Outcome.SUCCESS]
    r = xc_max_from(xs, o)
    assert r.xc_max == 0.48 and r.outcome_beyond is Outcome.INCOMPLETE_CLOSURE
    none = xc_max_from(xs[:2], o[:2])
    assert none.xc_max is None and none.outcome_beyond is Outcome.INCOMPLETE_CLOSURE
