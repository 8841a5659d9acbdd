"""The fast grid scan: the same answers as the one-cell scan, in any number of processes."""

import pytest

from compliant_grasp.analysis.solver import grid_scan as analytic_sweep

from compliant_grasp.analysis.solver import trials as solver
from compliant_grasp.models import EQUATOR, TWO_POINT, FingersOption, Scenario, SweepGrid

SMALL = SweepGrid(phi_step_deg=30.0, k_ratios=(0.1, 10.0), radii=(0.5, 0.9))


def _key(scan):
    return (scan.design, scan.r)


@pytest.fixture(scope="module")
def serial():
    return {_key(s): s for s in analytic_sweep.scan_grid(SMALL, workers=1)}


def test_every_cell_once_with_its_single_cell_scan(serial):
    assert len(serial) == len(SMALL.designs()) * len(SMALL.radii)
    for (design, r), scan in list(serial.items())[::3]:
        assert scan.xcmax[0] == solver.xc_max(design, r, Scenario(mu=SMALL.mu))
        assert [t.obj.xc for t in scan.trials] == list(scan.xcmax[0].xcs)
        assert all(t.backend == "analytic" and t.right.path is not None for t in scan.trials)


def test_processes_give_the_same_scans(serial):
    parallel = {_key(s): s for s in analytic_sweep.scan_grid(SMALL, workers=2, chunk=3)}
    assert parallel.keys() == serial.keys()
    for key, scan in serial.items():
        other = parallel[key]
        assert other.xcmax == scan.xcmax
        assert [(t.right.ending, t.left.ending, t.right.travel) for t in other.trials] == \
            [(t.right.ending, t.left.ending, t.right.travel) for t in scan.trials]


def test_several_readings_scan_to_the_last_first_success():
    readings = [(TWO_POINT, FingersOption.INDEPENDENT), (EQUATOR, FingersOption.COMMON_STOP)]
    grid = SweepGrid(phi_step_deg=45.0, k_ratios=(0.1,), radii=(0.9,))
    for scan in analytic_sweep.scan_grid(grid, readings=readings, workers=1):
        two, equator = scan.xcmax
        assert two == solver.xc_max(scan.design, scan.r, Scenario(), TWO_POINT)
        assert equator == solver.xc_max(scan.design, scan.r, Scenario(), EQUATOR, FingersOption.COMMON_STOP)


def test_step_certificate_on_a_small_grid():
    cert = analytic_sweep.certify_step(SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5, 0.9)), workers=1)
    assert cert.trials > 50
    assert cert.certified, (cert.outcome_changes, cert.xcmax_changes, cert.max_dtheta_deg)
