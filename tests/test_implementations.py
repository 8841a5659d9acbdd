"""The implementation comparison (MuJoCo Warp against the C engine): its classification, the float32 experiment, the
report section, and the engine implementation on validate and report.

The comparison runs on stores of stand-in backends (tests/fake_backend.py): MJWarp's stand-in moves the success
edge 0.05 l out, so every trial between the two edges flips. The float32 experiment's C runner is a stand-in
too, except in the one test that reruns a known flip in the real C engine: 60/30 deg, k1/k2 0.1, r/l 0.9,
xc 0.40, where the object's edge lies on link 2's line at rest (a tangency) and MJWarp succeeds where the C
engine ends at the deflection limit.
"""

import importlib.util
import json
import os

import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.report.build import build_report
from compliant_grasp.analysis.report.collect import collect
from compliant_grasp.analysis.report.implementations import implementations_section
from compliant_grasp.analysis.runs import run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.studies.float32_flips import (
    ENGINE_ERROR, FLOAT32, NUDGES, UNEXPLAINED, classify, float32_experiment, float32_step, nudged_runs,
)
from compliant_grasp.analysis.studies.implementations import compare_implementations
from compliant_grasp.models import EngineOptions, FingerDesign, FingersOption, GraspObject, Scenario, SweepGrid, TWO_POINT
from compliant_grasp.sim import mjwarp

from conftest import TINY_GRID
from fake_backend import fake_runner, fake_trial

GRID = SweepGrid(phi_step_deg=30.0, xc_step=0.05, k_ratios=(0.1, 10.0), radii=(0.5,))
SHIFT = 0.05  # MJWarp's stand-in edge, 0.05 l out of the C engine's


def _store(tmp_path, shift=SHIFT) -> ResultStore:
    store = ResultStore(tmp_path / "s.sqlite")
    with open(os.devnull, "w") as null:
        for runner in (fake_runner("analytic"), fake_runner("engine", chunk=4),
                       fake_runner(mjwarp.BACKEND, shift=shift, chunk=4)):
            run_sweep(GRID, runner, store, Scenario(), stream=null)
    return store


def _nudge(xc: float) -> int:
    """How many float32 steps xc lies off the grid's xc values."""
    return round((xc - round(xc / GRID.xc_step) * GRID.xc_step) / float32_step(xc))


def c_runner(shifts: dict | None = None, keep: bool = False):
    """A stand-in C engine: the C edge at the grid values, moved by shifts[nudge] at a nudged run (nudge names of
    NUDGES, read back from xc and the start gap); keep: a nudged xc gives the grid value's outcome."""
    shifts = shifts or {}

    def run(specs, options):
        y0 = round((options.start_gap - EngineOptions().start_gap) / float32_step(1.0))
        at = (lambda o: GraspObject(o.r, round(o.xc / GRID.xc_step) * GRID.xc_step)) if keep else (lambda o: o)
        out = []
        for d, o, s in specs:
            n = _nudge(o.xc)
            name = f"xc{n:+d}" if n else (f"y0{y0:+d}" if y0 else "control")
            out.append(fake_trial(d, at(o), s, "engine", shifts.get(name, 0.0)))
        return out

    return run


def test_nudges_are_one_float32_step_of_xc_or_the_start_height():
    options = EngineOptions()
    runs = nudged_runs(FingerDesign(60.0, 30.0, 0.1), GraspObject(0.9, 0.4), Scenario(), options)
    assert [n for n, _, _ in NUDGES] == ["control", "xc-1", "xc+1", "y0-1", "y0+1"] and len(runs) == len(NUDGES)
    xcs = [spec[1].xc for spec, _ in runs]
    gaps = [o.start_gap - options.start_gap for _, o in runs]
    assert xcs[0] == xcs[3] == xcs[4] == 0.4 and gaps[:3] == [0.0, 0.0, 0.0]
    assert xcs[2] - 0.4 == pytest.approx(2.0 ** -23) and 0.4 - xcs[1] == pytest.approx(2.0 ** -23)
    assert gaps[3] == pytest.approx(-(2.0 ** -23)) and gaps[4] == pytest.approx(2.0 ** -23)
    assert float32_step(3.0) == 2.0 ** -22  # at |xc| >= 2 l, the step of xc itself


def test_classify_reads_the_nudged_c_outcomes():
    assert classify("success", "deflection_limit", ("success", "deflection_limit")) == FLOAT32
    assert classify("error", "success", ("success", "error")) == FLOAT32  # the C engine errs the same way
    assert classify("success", "error", ("error", "error")) == ENGINE_ERROR
    assert classify("success", "released", ("released", "released")) == UNEXPLAINED


def test_identical_implementations_differ_nowhere(tmp_path):
    study = compare_implementations(_store(tmp_path, 0.0), GRID, run_c=c_runner())
    first = study["pairs"][0]
    assert study["mjwarp_vs_c_outcome_differences"] == [] and study["mjwarp_vs_c_xc_max_differences"] == []
    assert first["xc_max_equal"] == first["designs"] > 0
    assert sum(s["xc_max_equal"] for s in first["strata"]) == first["designs"]
    assert study["summary"]["non_degenerate_outcomes"]["share"] == 1.0
    assert study["mjwarp_vs_analytic"]["mjwarp_only"] == []


def test_flips_the_c_engine_repeats_one_float32_step_out_are_float32_explained(tmp_path):
    """The stand-in C engine takes MJWarp's edge one step outward: every flip is float32, and so every design."""
    study = compare_implementations(_store(tmp_path), GRID, run_c=c_runner({"xc+1": SHIFT}))
    flips = study["mjwarp_vs_c_outcome_differences"]
    strata = study["pairs"][0]["strata"]
    assert len(flips) == sum(s["matched_trials"] - s["agreeing"] for s in strata) > 0
    assert all(f["explanation"] == FLOAT32 and f["control_reproduced"] for f in flips)
    assert all(f["c_nudged"]["xc+1"] == f[mjwarp.BACKEND] for f in flips)
    designs = study["mjwarp_vs_c_xc_max_differences"]
    assert designs and all(d["explanation"] == FLOAT32 and d["flips"] for d in designs)
    by = study["summary"]["flips_by_explanation"]
    assert by[FLOAT32] == len(flips) and by[UNEXPLAINED] == 0
    # MJWarp's own differences from the analytic solver are exactly those the C engine does not share
    assert len(study["mjwarp_vs_analytic"]["mjwarp_only"]) == len(flips)


def test_a_start_height_nudge_alone_explains_a_flip(tmp_path):
    """The stand-in C engine keeps its outcome at both xc nudges but takes MJWarp's edge with the object started
    one float32 step lower: float32-explained through the start height."""
    study = compare_implementations(_store(tmp_path), GRID, run_c=c_runner({"y0-1": SHIFT}, keep=True))
    flips = study["mjwarp_vs_c_outcome_differences"]
    assert flips and all(f["explanation"] == FLOAT32 for f in flips)
    assert all(f["c_nudged"]["y0-1"] == f[mjwarp.BACKEND] != f["c_nudged"]["xc-1"] for f in flips)


def test_flips_the_c_engine_keeps_at_every_nudge_are_unexplained(tmp_path):
    study = compare_implementations(_store(tmp_path), GRID, run_c=c_runner(keep=True))
    flips = study["mjwarp_vs_c_outcome_differences"]
    assert flips and all(f["explanation"] == UNEXPLAINED for f in flips)
    assert all(d["explanation"] == UNEXPLAINED for d in study["mjwarp_vs_c_xc_max_differences"])
    share = study["summary"]["xc_max"]
    assert share["equal"] == share["designs"] - len(study["mjwarp_vs_c_xc_max_differences"])


def test_report_section_lists_every_flip_and_summary_holds_it(tmp_path):
    store = _store(tmp_path)
    html, study = implementations_section(store, GRID, run_c=c_runner({"xc+1": SHIFT}))
    flips = study["mjwarp_vs_c_outcome_differences"]
    assert "id='implementations'" in html
    assert html.count("<td>float32</td>") == len(flips) + len(study["mjwarp_vs_c_xc_max_differences"])


def test_report_without_mjwarp_rows_has_no_comparison_and_names_the_c_engine(tiny_report):
    summary = json.loads((tiny_report.parent / "summary.json").read_text())
    assert summary["implementations"] is None and summary["engine_impl"]["backend"] == "engine"
    assert "id='implementations'" not in tiny_report.read_text()


def test_report_of_mjwarp_shows_mjwarp_rows_never_the_c_engines(tmp_path):
    store = _store(tmp_path)
    d = collect(store, GRID, rerun_overlays=False, engine_impl="mjwarp")
    assert {t.backend for t in d.rows["engine"]} == {mjwarp.BACKEND}
    assert {t.backend for t in collect(store, GRID, rerun_overlays=False).rows["engine"]} == {"engine"}
    assert d.push["engine"].n_trials > 0


def test_report_engine_impl_reads_rows_without_the_extra(tmp_path, monkeypatch, capsys):
    """report only reads rows: --engine-impl mjwarp works without MuJoCo Warp, and its page names it."""
    with ResultStore(tmp_path / "s.sqlite") as store, open(os.devnull, "w") as null:
        for runner in (fake_runner("analytic"), fake_runner(mjwarp.BACKEND, chunk=4)):
            run_sweep(TINY_GRID, runner, store, Scenario(), stream=null)
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco_warp" else real(name, *a))
    rc = main(["report", "--engine-impl", "mjwarp", "--store", str(tmp_path / "s.sqlite"), "-o", str(tmp_path / "r"),
               "--quick", "--phi-step", "45"])
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert rc == 0 and "MuJoCo Warp" in (tmp_path / "r" / "index.html").read_text()
    assert summary["engine_impl"]["backend"] == mjwarp.BACKEND and summary["store"]["trials"]["engine"] > 0
    capsys.readouterr()


def test_validate_engine_impl_mjwarp_without_the_extra_exits_2_in_one_line(tmp_path, monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco_warp" else real(name, *a))
    rc = main(["validate", "--quick", "--engine-impl", "mjwarp", "--store", str(tmp_path / "s.sqlite"),
               "-o", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and mjwarp.INSTALL in err[0]
    assert not (tmp_path / "r" / "index.html").exists()


@pytest.mark.parametrize("argv, named", [
    (["validate", "--quick", "--engine-impl", "gpu"], "--engine-impl"),
    (["validate", "--quick", "--engine-impl", "mjwarp", "--grasp"], "--grasp"),
    (["sweep", "--backend", "analytic", "--engine-impl", "mjwarp"], "--engine-impl"),
])
def test_bad_engine_impl_use_exits_2_in_one_line(tmp_path, capsys, argv, named):
    with pytest.raises(SystemExit) as e:
        rc = main(argv + ["--store", str(tmp_path / "s.sqlite")])
        raise SystemExit(rc)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and named in err[0]
    assert not (tmp_path / "s.sqlite").exists()


def test_known_flip_is_float32_explained_in_the_c_engine():
    """60/30, k1/k2 0.1, r/l 0.9, xc 0.40: MJWarp succeeds (the left finger's link 2 touches at rest: a tangency),
    the C engine ends at the deflection limit; one float32 step inward the C engine succeeds too."""
    design, obj, scenario = FingerDesign(60.0, 30.0, 0.1), GraspObject(0.9, 0.4), Scenario()
    flip = {"design": design, "obj": obj, "scenario": scenario, "options": "",
            mjwarp.BACKEND: "success", "engine": "deflection_limit"}
    (out,) = float32_experiment([flip], TWO_POINT, FingersOption.INDEPENDENT)
    assert out["control_reproduced"] and out["c_rerun"] == "deflection_limit"
    assert out["c_nudged"]["xc-1"] == "success" and out["c_nudged"]["xc+1"] == "deflection_limit"
    assert out["explanation"] == FLOAT32


def test_validate_engine_impl_mjwarp_sweeps_and_reports_mjwarp_rows_only(tmp_path, monkeypatch):
    """validate under mjwarp stores its engine sweeps as backend mjwarp, reports them as the engine side, labelled,
    and leaves the C engine's rows alone."""
    job = importlib.import_module("compliant_grasp.analysis.jobs.validate")  # the module (the package exports the function)

    made = []

    def runner(backend, engine_impl="c"):
        made.append((backend, engine_impl))
        name = backend if backend == "analytic" else (mjwarp.BACKEND if engine_impl == "mjwarp" else "engine")
        return fake_runner(name, chunk=None if backend == "analytic" else 4)

    monkeypatch.setattr(job, "_runner", runner)
    with open(os.devnull, "w") as null:
        index = job.validate(tmp_path / "s.sqlite", tmp_path / "r", quick=True, stream=null, grid=TINY_GRID,
                             engine_impl="mjwarp")
    with ResultStore(tmp_path / "s.sqlite", readonly=True) as store:
        assert store.count(mjwarp.BACKEND) > 0 and store.count("engine") == 0
    assert ("engine", "mjwarp") in made and ("engine", "c") not in made
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["engine_impl"]["backend"] == mjwarp.BACKEND and summary["implementations"] is None
    assert "MuJoCo Warp" in index.read_text()
