"""The disagreement atlas: classes from hand-built scans, experiments stored and reused, the command's bad input.

The classification runs on two hand-built scans whose trials disagree in both
directions of a confusion cell, on and off the degenerate designs, and with an
engine error. The job and its resume run on the stand-in backend
(tests/fake_backend.py) with the engine and the analytic solver replaced by it, so
that what is simulated can be counted; the knee experiment runs the real engine.
"""

from __future__ import annotations

import json

import pytest

from compliant_grasp.analysis import solver
from compliant_grasp import sim
from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.evaluation.atlas import KNEE_SINGULARITY_TEXT, disagreements, entries, sample
from compliant_grasp.analysis.evaluation.workspace import Scans
from compliant_grasp.analysis.jobs.atlas import run_atlas_job
from compliant_grasp.analysis.runs import run_sweep
from compliant_grasp.analysis.store import ResultStore, StoredTrial
from compliant_grasp.analysis.store.atlas_table import AtlasTable
from compliant_grasp.models import (
    ContactSite, Ending, Finger, FingerDesign, FingerPath, FingerResult, GraspObject, Link1Policy, Scenario, Status,
    SweepGrid,
)

from fake_backend import fake_runner, fake_trial

GRID = SweepGrid(phi_step_deg=30.0, xc_step=0.05, k_ratios=(1.0,), radii=(0.5,))


def _finger(ending: Ending, message: str = "", status: Status = Status.OK, finger=Finger.RIGHT) -> FingerResult:
    return FingerResult(finger, ending, ContactSite.TIP, 1.0, 0.3, -0.1, -0.2, (), FingerPath.empty(), status, message)


def _stored(backend: str, cell: tuple, xc: float, right: FingerResult) -> StoredTrial:
    design, obj = FingerDesign(cell[0], cell[1], cell[2]), GraspObject(cell[3], xc)
    if right.ending is Ending.TWO_POINT:  # the stand-in's two-point finger succeeds under the default reading
        right = fake_trial(design, GraspObject(cell[3], 0.0), Scenario()).right
    left = _finger(Ending.NO_CONTACT, finger=Finger.LEFT)
    return StoredTrial(f"{backend}{cell}{xc}", backend, design, obj, Scenario(), "", "v", right, left)


def _scans(backend: str, trials: dict) -> Scans:
    cells: dict = {}
    for (cell, xc), right in trials.items():
        cells.setdefault(cell, {})[round(xc, 9)] = _stored(backend, cell, xc, right)
    return Scans(backend, Link1Policy.PUSH, "", GRID, cells)


QS, STRAIGHT = (30.0, 30.0, 1.0, 0.5), (30.0, 0.0, 1.0, 0.5)
KNEE = "jammed: " + KNEE_SINGULARITY_TEXT + ", where the force needed to advance grows without bound"
ANALYTIC = {(QS, 0.2): _finger(Ending.TWO_POINT), (QS, 0.25): _finger(Ending.JAMMED, KNEE),
            (QS, 0.3): _finger(Ending.RELEASED), (STRAIGHT, 0.2): _finger(Ending.JAMMED, "jammed: straight"),
            (STRAIGHT, 0.25): _finger(Ending.DEFLECTION_LIMIT)}
ENGINE = {(QS, 0.2): _finger(Ending.JAMMED), (QS, 0.25): _finger(Ending.TWO_POINT),
          (QS, 0.3): _finger(Ending.RELEASED), (STRAIGHT, 0.2): _finger(Ending.DEFLECTION_LIMIT),
          (STRAIGHT, 0.25): _finger(Ending.JAMMED, "penetration beyond penetration_tol=0.01 l", Status.ERROR)}


def test_both_directions_of_a_cell_are_separate_classes_with_their_mechanisms():
    members = disagreements(_scans("analytic", ANALYTIC), _scans("engine", ENGINE))
    assert len(members) == 4  # the agreeing released trial is left out
    found = {(e.stratum, e.analytic, e.engine, e.mechanism): [(m.cell, m.xc) for m in e.members]
             for e in entries(members)}
    assert found == {
        ("quasi_static", "success", "jammed", "contact_compliance"): [(QS, 0.2)],
        ("quasi_static", "jammed", "success", "knee_singularity"): [(QS, 0.25)],
        ("degenerate", "jammed", "deflection_limit", "knee_bifurcation"): [(STRAIGHT, 0.2)],
        ("degenerate", "deflection_limit", "error", "engine_error"): [(STRAIGHT, 0.25)],
    }


def test_the_sample_is_deterministic_evenly_spaced_and_bounded():
    members = tuple(range(100))
    assert sample(members, 4) == (0, 25, 50, 75) == sample(members, 4)
    assert sample(members[:3], 4) == (0, 1, 2)


@pytest.mark.parametrize("argv, needle", [
    (["atlas", "--store", "/nonexistent/s.sqlite", "-o", "OUT"], "--store /nonexistent/s.sqlite: no such file"),
    (["atlas", "--sample-size", "0", "-o", "OUT"], "--sample-size"),
    (["atlas", "--sample-size", "many", "-o", "OUT"], "--sample-size"),
])
def test_bad_input_is_one_line_and_exit_2(argv, needle, tmp_path, capsys):
    argv = [str(tmp_path / a) if a == "OUT" else a for a in argv]
    with pytest.raises(SystemExit) if "--sample-size" in argv else _nothing() as raised:
        rc = main(argv)
    rc = raised.value.code if raised is not None and hasattr(raised, "value") else rc
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and needle in err[0] and "Traceback" not in err[0]


class _nothing:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def test_a_store_without_engine_trials_is_refused_in_one_line(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    with ResultStore(store) as s, open("/dev/null", "w") as null:
        run_sweep(GRID, fake_runner("analytic"), s, Scenario(), stream=null)
    assert main(["atlas", "--store", str(store), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds no engine trials" in err[0]


@pytest.fixture
def counted(monkeypatch):
    """The engine and the analytic solver replaced by the stand-in (the engine's edge 0.05 l further out, moved
    back by a stiffer contact), counting the trials each simulates."""
    calls = {"engine": 0, "analytic": 0}

    def engine(specs, options=None, stats=None):
        for d, o, s in specs:
            calls["engine"] += 1
            yield [fake_trial(d, o, s, "engine", 0.0 if options.solref[0] < 0.01 else 0.05)]

    def analytic(specs, options=None):
        for d, o, s in specs:
            calls["analytic"] += 1
            yield [fake_trial(d, o, s, "analytic")]

    monkeypatch.setattr(sim, "run_trials", engine)
    monkeypatch.setattr(solver, "run_trials", analytic)
    return calls


def test_a_rerun_simulates_nothing_and_writes_the_same_atlas(tmp_path, counted):
    store = tmp_path / "s.sqlite"
    with ResultStore(store) as s, open("/dev/null", "w") as null:
        run_sweep(GRID, fake_runner("analytic"), s, Scenario(), stream=null)
        run_sweep(GRID, fake_runner("engine", shift=0.05), s, Scenario(), stream=null)
    with open("/dev/null", "w") as null:
        first, _ = run_atlas_job(store, tmp_path / "a", GRID, 4, null)
        ran = dict(counted)
        second, path = run_atlas_job(store, tmp_path / "b", GRID, 4, null)
    assert ran["engine"] > 0 and counted == ran  # the second run simulated nothing
    assert first["simulated_this_run"] > 0 and second["simulated_this_run"] == 0
    strip = (lambda a: {k: v for k, v in a.items() if k != "simulated_this_run"})
    assert strip(first) == strip(second) == strip(json.loads(path.read_text()))
    with ResultStore(store) as s:
        assert AtlasTable(s).count() == ran["engine"] + ran["analytic"]
    # the stand-in's disagreement (engine edge 0.05 l out) is undone by the stiffer contact: that level moves all
    compliance = [r for r in first["entries"] if r["mechanism"] == "contact_compliance"]
    assert compliance and all(r["share_moved"] == 1.0 and r["control_share"] == 0.0 for r in compliance)
