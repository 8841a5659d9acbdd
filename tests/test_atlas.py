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
from compliant_grasp.analysis.evaluation import confusion
from compliant_grasp.analysis.report.atlas import stored_atlas
from compliant_grasp.analysis.report.build import build_report
from compliant_grasp.analysis.report.collect import report_scans
from compliant_grasp.analysis.runs import run_sweep
from compliant_grasp.analysis.store import ResultStore, StoredTrial
from compliant_grasp.analysis.store.atlas_table import AtlasTable
from compliant_grasp.analysis.studies.atlas import EXPERIMENTS, Runner, run_level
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
        ("quasi_static", "success", "jammed", "engine_dynamics"): [(QS, 0.2)],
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
    dynamics = [r for r in first["entries"] if r["mechanism"] == "engine_dynamics"]
    assert dynamics and all(r["share_moved"] == 1.0 and r["control_share"] == 0.0 for r in dynamics)


def test_the_knee_class_engine_jams_where_the_analytic_push_does_once_its_knee_is_sharp(tmp_path):
    """50/15, k1/k2 10, r/l 0.5, xc 0.74: the analytic contact runs into the knee and jams (travel 0.88); the
    engine, whose capsules of radius eps round the knee, rolls past to two-point contact (travel 1.24). Halving
    eps sharpens the engine's knee and it jams too (at 0.93 l); doubling it leaves the success."""
    design, obj = FingerDesign(50.0, 15.0, 10.0), GraspObject(0.5, 0.74)
    analytic = solver.run_trial(design, obj, Scenario())
    assert analytic.outcome.value == "jammed" and KNEE_SINGULARITY_TEXT in analytic.right.message
    ta = StoredTrial("a", "analytic", design, obj, Scenario(), "", "v", analytic.right, analytic.left)
    levels = EXPERIMENTS["knee_singularity"]
    sharp, rounder = levels[0], levels[2]
    assert sharp.engine == {"eps": 0.005} and rounder.engine == {"eps": 0.02} and sharp.toward and not rounder.toward
    with ResultStore(tmp_path / "s.sqlite") as store:
        runner = Runner(store)
        moved = run_level(runner, sharp, [(ta, None)], False, "knee")
        kept = run_level(runner, rounder, [(ta, None)], False, "knee")
    assert moved["run"] == 1 and moved["moved"] == 1  # engine jammed, as the analytic push
    assert kept["run"] == 1 and kept["moved"] == 0  # a rounder knee: the engine still succeeds


def test_the_report_shows_the_atlas_only_when_the_store_holds_its_trials(tmp_path, counted):
    store = tmp_path / "s.sqlite"
    with ResultStore(store) as s, open("/dev/null", "w") as null:
        run_sweep(GRID, fake_runner("analytic"), s, Scenario(), stream=null)
        run_sweep(GRID, fake_runner("engine", shift=0.05), s, Scenario(), stream=null)
        scans = [report_scans(s, b, GRID, Link1Policy.PUSH) for b in ("analytic", "engine")]
        assert stored_atlas(s, *scans) is None  # no atlas trials: no section, no summary entry
        before = confusion(*scans).to_json()
    with open("/dev/null", "w") as null:
        atlas, _ = run_atlas_job(store, tmp_path / "a", GRID, 4, null)
    ran = dict(counted)
    with ResultStore(store, readonly=True) as s:
        page = build_report(s, GRID, tmp_path / "r", rerun_overlays=False)
    summary = json.loads((page.parent / "summary.json").read_text())
    assert counted == ran  # the report simulated nothing
    strip = (lambda a: {k: v for k, v in a.items() if k not in ("simulated_this_run", "grid", "sample_size")})
    assert strip(summary["atlas"]) == strip(atlas) and 'id="atlas"' in page.read_text()
    assert summary["confusion"] == before  # the atlas's trials never enter the main comparison
