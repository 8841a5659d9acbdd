"""The push-speed and time-step certificate: per-setting stores, (xc)max compared cell by cell."""

import json

from compliant_grasp.analysis.studies.speed_certificate import certify_settings, store_name
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.evaluation.workspace import load_scans, workspace
from compliant_grasp.models import SweepGrid
from compliant_grasp.sim.convergence import coarsest

GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.1)


def _values(folder, speed, timestep):
    with ResultStore(folder / store_name(speed, timestep)) as store:
        trials = store.trials("engine")
        assert {t.scenario.push_speed for t in trials} == {speed}  # one setting per store
        assert {json.loads(t.options)["timestep"] for t in trials} == {timestep}
        return {c: w.value for c, w in workspace(load_scans(store, "engine", GRID)).cells.items() if w.complete}


def _check_pair(pair, coarse, fine):
    both = set(coarse) & set(fine)
    moved = [c for c in both if abs(coarse[c] - fine[c]) > 1e-9]
    assert pair["cells"] == len(both) > 0
    assert pair["changed"] == len(moved)
    assert pair["certified"] == all(abs(coarse[c] - fine[c]) <= GRID.xc_step + 1e-9 for c in both)
    off_edge = [c for c in both if c[0] > 0 and c[1] > 0]  # phi1 = 0 and phi2 = 0 are the degenerate edges
    assert pair["cells_off_degenerate_edge"] == len(off_edge) > 0
    assert pair["certified_off_degenerate_edge"] == all(abs(coarse[c] - fine[c]) <= GRID.xc_step + 1e-9
                                                        for c in off_edge)


def test_certificate_compares_each_cell_of_its_own_stores(tmp_path):
    result = certify_settings(GRID, [0.4, 0.2], tmp_path, timesteps=[0.005, 0.0025])
    speed_pair, step_pair = result["pairs"]
    assert speed_pair["halved"] == "push_speed" and step_pair["halved"] == "timestep"
    assert speed_pair["from"] == [0.4, 0.005] and speed_pair["to"] == [0.2, 0.005]
    v = result["chosen_speed"]
    assert v == (0.4 if speed_pair["certified"] else 0.2)
    assert result["chosen_speed_off_degenerate_edge"] == (0.4 if speed_pair["certified_off_degenerate_edge"] else 0.2)
    assert step_pair["from"] == [v, 0.005] and step_pair["to"] == [v, 0.0025]
    _check_pair(speed_pair, _values(tmp_path, 0.4, 0.005), _values(tmp_path, 0.2, 0.005))
    _check_pair(step_pair, _values(tmp_path, v, 0.005), _values(tmp_path, v, 0.0025))
    # each setting is swept once, even when the time-step halving reuses a speed level
    settings = [(r["push_speed"], r["timestep"]) for r in result["runs"]]
    assert len(settings) == len(set(settings)) == 3
    # a streamed scan stores the trials it reads: at most those it ran (analysis/runs/sweep.py)
    assert all(0 < r["stored_trials"] <= r["trials_run"] for r in result["runs"])


def test_a_rerun_resumes_from_the_stores(tmp_path):
    first = certify_settings(GRID, [0.4, 0.2], tmp_path)
    again = certify_settings(GRID, [0.4, 0.2], tmp_path)
    assert all(r["trials_run"] == 0 for r in again["runs"])
    # a resumed certificate still describes each setting's whole sweep
    assert [(r["stored_trials"], r["stored_errors"]) for r in again["runs"]] == \
        [(r["stored_trials"], r["stored_errors"]) for r in first["runs"]]
    assert again["pairs"] == first["pairs"]


def test_the_chosen_setting_is_the_coarsest_from_which_every_halving_converges():
    levels = [0.4, 0.2, 0.1, 0.05]
    assert coarsest(levels, [True, True, True]) == 0.4
    assert coarsest(levels, [True, False, True]) == 0.1  # a certified halving above an uncertified one is not enough
    assert coarsest(levels, [False, False, False]) == 0.05


def test_the_report_names_the_chosen_speed_or_says_that_none_certified():
    from compliant_grasp.analysis.report.sections import chosen as _chosen

    cert = {"chosen_speed": 0.05, "chosen_speed_off_degenerate_edge": 0.1,
            "pairs": [{"halved": "push_speed", "certified": False, "certified_off_degenerate_edge": False},
                      {"halved": "push_speed", "certified": False, "certified_off_degenerate_edge": True}]}
    assert _chosen(cert, "certified", "chosen_speed").startswith("none (no speed halving is certified")
    assert _chosen(cert, "certified_off_degenerate_edge", "chosen_speed_off_degenerate_edge") == "0.1 l/s"
    assert _chosen({"pairs": []}, "certified", "chosen_speed") == "-"  # a certificate from before the split
