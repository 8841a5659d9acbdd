"""Shared fixtures."""

import pytest

from compliant_grasp.models import FingerDesign, GraspObject, JamRule, Scenario, SweepGrid

TINY_GRID = SweepGrid(phi_step_deg=45.0, xc_step=0.05)


@pytest.fixture
def optimum_design():
    """The paper's near-optimum design (phi1 25, phi2 45, k1/k2 0.1)."""
    return FingerDesign(25.0, 45.0, 0.1)


@pytest.fixture
def large_object():
    return GraspObject(0.9, 0.4)


@pytest.fixture
def paper_scenario():
    return Scenario(mu=2.0)


@pytest.fixture(scope="session")
def tiny_report(tmp_path_factory):
    """A whole report (index.html and its files) of a tiny grid swept by two stand-in backends, made once."""
    from compliant_grasp.analysis.report.build import build_report
    from compliant_grasp.analysis.runs import run_sweep
    from compliant_grasp.analysis.store import ResultStore

    from fake_backend import fake_runner

    tmp = tmp_path_factory.mktemp("report")
    with ResultStore(tmp / "s.sqlite") as store, open("/dev/null", "w") as null:
        for policy in ("push", "actuate"):
            run_sweep(TINY_GRID, fake_runner("analytic"), store, Scenario(link1_policy=policy), stream=null)
            run_sweep(TINY_GRID, fake_runner("engine", shift=0.03, chunk=4, snap_dt=0.002), store,
                      Scenario(link1_policy=policy), stream=null)
        run_sweep(TINY_GRID, fake_runner("analytic"), store, Scenario(jam_rule=JamRule.STOP), stream=null)
        return build_report(store, TINY_GRID, tmp / "report", rerun_overlays=False)
