"""The push-speed certificate: per-speed stores, (xc)max compared cell by cell."""

from compliant_grasp.analysis.speed_certificate import certify_speeds
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.workspace import load_scans, workspace
from compliant_grasp.models import SweepGrid

GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.1)


def test_certificate_compares_each_cell_of_its_own_stores(tmp_path):
    result = certify_speeds(GRID, [0.2, 0.1], tmp_path)
    (pair,) = result["pairs"]
    values = {}
    for v in (0.2, 0.1):
        with ResultStore(tmp_path / f"speed_{v:g}.sqlite") as store:
            assert {t.scenario.push_speed for t in store.trials("engine")} == {v}  # one speed per store
            values[v] = {c: w.value for c, w in workspace(load_scans(store, "engine", GRID)).cells.items()
                         if w.complete}
    both = set(values[0.2]) & set(values[0.1])
    moved = [c for c in both if abs(values[0.2][c] - values[0.1][c]) > 1e-9]
    assert pair["cells"] == len(both) > 0
    assert pair["changed"] == len(moved)
    assert pair["certified"] == all(abs(values[0.2][c] - values[0.1][c]) <= GRID.xc_step + 1e-9 for c in both)
    assert [r["push_speed"] for r in result["runs"]] == [0.2, 0.1]


def test_a_rerun_resumes_from_the_stores(tmp_path):
    first = certify_speeds(GRID, [0.2, 0.1], tmp_path)
    again = certify_speeds(GRID, [0.2, 0.1], tmp_path)
    assert all(r["trials_run"] == 0 for r in again["runs"])
    assert again["pairs"] == first["pairs"]
