"""Friction and width studies from the store: reference unchanged, reruns solve nothing, width = (xc)max / reach."""

import math

import pytest

from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.studies.friction_width import MIN_REACH, friction_study, width_study
from compliant_grasp.models import FingerDesign, SweepGrid, rest_reach

TINY = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.05)
NULL = open("/dev/null", "w")


def test_friction_study_compares_with_the_reference_and_is_incremental(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        f = friction_study(store, TINY, (0.2,), stream=NULL)
        n = store.count("analytic")
        again = friction_study(store, TINY, (0.2,), stream=NULL)
        assert store.count("analytic") == n
    assert f.mus == (0.2, 2.0) and f.to_json() == again.to_json()
    ref = f.changes[2.0]
    assert ref["designs"] == 6 and ref["max_abs"] == 0.0 and ref["share_within"] == 1.0
    low = f.changes[0.2]
    assert low["designs"] == 6 and 0.0 <= low["share_within"] <= 1.0
    assert low["max_abs"] >= low["mean_abs"] >= 0.0
    # every panel of each mu is there, with its maximum among its values
    for mu in f.mus:
        (panel,) = f.panels[mu]
        values = [v for row in panel["values"] for v in row if v is not None]
        assert panel["max"] == pytest.approx(max(values), abs=1e-12)


def test_width_normalised_values_are_xc_max_over_reach(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        w = width_study(store, TINY, stream=NULL)
    (panel,) = w.panels
    link, width = panel["link"], panel["width"]
    angles = link["angles"]
    checked = 0
    for i, p1 in enumerate(angles):
        for j, p2 in enumerate(angles):
            v = link["values"][i][j]
            if v is None:
                assert width["values"][i][j] is None
                continue
            reach = rest_reach(FingerDesign(p1, p2))
            if reach < MIN_REACH:  # phi1 = 90: a grasper with no width
                assert width["values"][i][j] is None
            else:
                assert width["values"][i][j] == pytest.approx(v / reach, rel=1e-12)
                checked += 1
    assert checked >= 3 and math.isfinite(width["max"])
