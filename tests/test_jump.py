"""The analytic jump (SPEC section 2, item 4, ``jam_rule``): stop reproduces the earlier push; snap jumps."""

import json
import math
import pathlib

import pytest

from compliant_grasp.analysis import solver
from compliant_grasp.models import FingerDesign, GraspObject, Scenario

FIXTURE = pathlib.Path(__file__).parent / "data" / "jam_stop_fixture.json"


def _fixture_trials():
    return json.loads(FIXTURE.read_text())["trials"]


def test_stop_reproduces_the_fixture_exactly():
    """Every sampled trial's fingers end as recorded before the jump existed (floats to 1e-12)."""
    for row in _fixture_trials():
        d = FingerDesign(row["phi1_deg"], row["phi2_deg"], row["k_ratio"])
        t = solver.run_trial(d, GraspObject(row["r"], row["xc"]),
                             Scenario(link1_policy=row["link1_policy"], jam_rule="stop"))
        for f in (t.right, t.left):
            want = row["fingers"][f.finger.value]
            where = f"{row} {f.finger.value}"
            assert f.ending.value == want["ending"], where
            assert f.message == want["message"], where
            assert f.snaps == (), where
            for name in ("travel", "theta1", "theta2"):
                assert getattr(f, name) == pytest.approx(want[name], rel=0.0, abs=1e-12), f"{where} {name}"
