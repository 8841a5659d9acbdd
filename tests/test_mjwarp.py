"""MuJoCo Warp against the C engine on the CPU: the same pushes, the same outcomes, paths within float32's reach.

The trials are the twelve clear-cut trials of test_sim_agreement (far from any
outcome boundary) and a snapping push (test_sim_snaps): every one runs as a
world of one batched MJWarp model, with per-world design parameters, and is
classified by the C driver's detection. Outcomes, endings, messages, the
deciding finger and the first-contact site must equal the C engine's; the
deflections along the path and at the end, and the snap's travel and
deflections, must lie within the tolerances below, set from the measured
differences (see each constant). Skipped without the [warp] extra, except in
CI, which installs it.
"""

import importlib.util
import math
import os

import numpy as np
import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.runs import engine_runner, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.versions import version_of
from compliant_grasp.analysis.studies.implementations import compare_implementations
from compliant_grasp.models import (
    EngineOptions, FingerDesign, GraspObject, MissingDependencyError, Scenario, SweepGrid,
)
from compliant_grasp.sim import driver, mjwarp
from compliant_grasp.sim.mjwarp.batch import SharedFieldError, WarpBatch, varying_fields
from compliant_grasp.sim.model import finger_model

from fake_backend import fake_runner
from test_sim_agreement import CLEAR_CUT

SNAPS = ((50, 20, 0.1, 0.9, 0.55),)  # the tip loses its cone near travel 0.34 and link 2 snaps back
# Tolerances, about twice the differences measured on this set (mujoco-warp 4.2.0 on warp's cpu device against
# the C engine, mujoco 4.2.0): at the push's end th1 within 0.014 deg and th2 within 0.24 deg (60/20/1, r 0.5,
# xc 0.5: the tip slides while link 2 turns back), travel within 0.001 l (four substeps); along quasi-static paths
# th1 within 0.12 deg and th2 within 0.24 deg. The snap opens 0.0035 l earlier in MJWarp, th2 before the jump
# within 0.40 deg and after it within 0.07 deg. During the jump itself (about SNAP_SPAN of travel) the paths
# differ by up to 10 deg at equal travel, a shift in time of a fast motion, so that stretch is not compared.
END_DEG = 0.5  # deflections at the end of each push [deg]
PATH_DEG = 0.5  # deflections along each path, compared at the C path's travels [deg]
TRAVEL_TOL = 0.005  # travel at the end of each push [l]: one path point
SNAP_TRAVEL_TOL = 0.005  # the snap's opening travel [l] (analysis.evaluation.snaps.SNAP_TRAVEL_TOL)
SNAP_DEG = 1.0  # the snap's deflections before and after the jump [deg]
SNAP_SPAN = 0.03  # travel a snap's jump lasts [l] (measured: 0.343 to 0.373 l on the snap above)


def _need_mjwarp():
    """Skip without MuJoCo Warp, except in CI, which installs the [warp] extra so that this path is tested."""
    if not mjwarp.available():
        if os.environ.get("CI"):
            pytest.fail("MuJoCo Warp is missing in CI: .ci/run installs the [warp] extra")
        pytest.skip("MuJoCo Warp is the optional [warp] extra; install it to run this test")


def _specs(cases):
    return [(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario()) for p1, p2, k, r, xc in cases]


@pytest.fixture(scope="module")
def both():
    """(C results, MJWarp results) by (design, object): every trial of the set in one batch of each."""
    _need_mjwarp()
    specs = _specs([case for case, _ in CLEAR_CUT] + list(SNAPS))
    c = {(t.design, t.obj): t for g in driver.run_trials(specs, EngineOptions()) for t in g}
    w = {(t.design, t.obj): t for g in mjwarp.run_trials(specs, EngineOptions()) for t in g}
    return c, w


ALL = [case for case, _ in CLEAR_CUT] + list(SNAPS)


@pytest.mark.parametrize("case", ALL, ids=str)
def test_mjwarp_outcome_and_ending_equal_the_c_engine(both, case):
    (key,) = [(s[0], s[1]) for s in _specs([case])]
    c, w = both[0][key], both[1][key]
    assert w.backend == mjwarp.BACKEND and c.backend == driver.BACKEND
    assert w.outcome is c.outcome, (w.message, c.message)
    for fc, fw in ((c.right, w.right), (c.left, w.left)):
        assert fw.status is fc.status and fw.ending is fc.ending and fw.message == fc.message
        assert fw.first_contact is fc.first_contact and len(fw.snaps) == len(fc.snaps)
        assert [p.site for p in fw.contacts] == [p.site for p in fc.contacts]
        if not len(fc.path):
            continue
        assert abs(fw.travel - fc.travel) <= TRAVEL_TOL
        assert abs(math.degrees(fw.theta1 - fc.theta1)) <= END_DEG
        assert abs(math.degrees(fw.theta2 - fc.theta2)) <= END_DEG
        # along the path, at the C path's travels (within the span both cover, outside the jumps)
        span = (fc.path.y >= fw.path.y[0]) & (fc.path.y <= fw.path.y[-1])
        for sc, sw in zip(fc.snaps, fw.snaps):
            low, high = min(sc.travel, sw.travel) - SNAP_TRAVEL_TOL, max(sc.travel, sw.travel) + SNAP_SPAN
            span &= (fc.path.y < low) | (fc.path.y > high)
        for c_th, w_th in ((fc.path.th1, fw.path.th1), (fc.path.th2, fw.path.th2)):
            differ = np.abs(np.interp(fc.path.y[span], fw.path.y, w_th) - c_th[span])
            assert math.degrees(float(differ.max())) <= PATH_DEG


def test_mjwarp_sees_the_c_engines_snap(both):
    (key,) = [(s[0], s[1]) for s in _specs(SNAPS)]
    (sc,), (sw,) = both[0][key].right.snaps, both[1][key].right.snaps
    assert abs(sw.travel - sc.travel) <= SNAP_TRAVEL_TOL
    for a, b in ((sw.th1_before, sc.th1_before), (sw.th2_before, sc.th2_before), (sw.th1_after, sc.th1_after),
                 (sw.th2_after, sc.th2_after)):
        assert abs(math.degrees(a - b)) <= SNAP_DEG
    assert sw.landed is sc.landed


def test_quasi_static_pushes_snap_in_neither(both):
    for case, _ in CLEAR_CUT:
        (key,) = [(s[0], s[1]) for s in _specs([case])]
        assert [len(f.snaps) for f in (both[1][key].right, both[1][key].left)] == \
               [len(f.snaps) for f in (both[0][key].right, both[0][key].left)]


def test_per_world_fields_are_those_a_design_changes():
    """The batched model's per-world fields: the rest pose, springs, dampers, radius, friction and drive gain."""
    _need_mjwarp()
    engine = EngineOptions()
    fields = set(varying_fields(finger_model(FingerDesign(25, 45, 0.1), 0.9, Scenario(), engine), engine))
    assert {"body_quat", "jnt_stiffness", "dof_damping", "dof_armature", "jnt_range", "geom_size", "pair_friction",
            "actuator_gainprm", "actuator_biasprm"} <= fields
    assert "pair_gap" not in fields  # an engine option, shared by every world of a run


def test_a_model_differing_in_a_shared_field_is_refused():
    """A world whose model differs in a field the worlds share (here the touch margin, an engine option) is
    refused, never run with the template's value."""
    _need_mjwarp()
    design, scenario = FingerDesign(25, 45, 0.1), Scenario()
    engine = EngineOptions()
    batch = WarpBatch(finger_model(design, 0.9, scenario, engine), 2, engine=engine)
    other = finger_model(design, 0.9, scenario, EngineOptions(touch_margin=0.004))
    with pytest.raises(SharedFieldError, match="pair_gap"):
        batch.set_models([other, other])


def test_mjwarp_rows_are_their_own_backend_and_version():
    assert version_of(mjwarp.BACKEND) != version_of(driver.BACKEND)
    assert "mjwarp" in version_of(mjwarp.BACKEND)
    if mjwarp.available():
        assert engine_runner(impl="mjwarp").name == mjwarp.BACKEND
    assert engine_runner().name == driver.BACKEND


def test_without_the_extra_engine_impl_mjwarp_exits_2_naming_the_install(monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco_warp" else real(name, *a))
    with pytest.raises(MissingDependencyError):
        mjwarp.require()
    rc = main(["trial", "--backend", "engine", "--engine-impl", "mjwarp", "--phi1", "25", "--phi2", "45",
               "--r", "0.9", "--xc", "0.3"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert mjwarp.INSTALL in err[0] and "--engine-impl mjwarp" in err[0]


# -- the implementation comparison, on a synthetic store of stand-in backends (tests/fake_backend.py) ----------------

STUDY_GRID = SweepGrid(phi_step_deg=30.0, xc_step=0.05, k_ratios=(0.1, 10.0), radii=(0.5,))


def _study_store(tmp_path, mjwarp_shift):
    store = ResultStore(tmp_path / "s.sqlite")
    with open(os.devnull, "w") as null:
        for runner in (fake_runner("analytic"), fake_runner("engine"), fake_runner(mjwarp.BACKEND, shift=mjwarp_shift)):
            run_sweep(STUDY_GRID, runner, store, Scenario(), stream=null)
    return store


def test_study_of_identical_implementations_finds_no_difference(tmp_path):
    study = compare_implementations(_study_store(tmp_path, 0.0), STUDY_GRID, run_c=None)
    first = study["pairs"][0]
    assert (first["first"], first["second"]) == (mjwarp.BACKEND, "engine")
    assert study["mjwarp_vs_c_outcome_differences"] == [] and first["xc_max_differences"] == []
    assert first["xc_max_equal"] == first["designs"] > 0
    assert study["mjwarp_vs_c_non_degenerate"]["share"] == 1.0


def test_study_lists_every_outcome_difference_with_its_stratum(tmp_path):
    """MJWarp's stand-in moves the success edge 0.05 l out: every trial between the two edges differs, and is
    listed; their count is the per-stratum disagreement."""
    store = _study_store(tmp_path, 0.05)
    study = compare_implementations(store, STUDY_GRID, run_c=None)  # the float32 experiment: test_implementations
    flips = study["mjwarp_vs_c_outcome_differences"]
    strata = study["pairs"][0]["strata"]
    assert len(flips) == sum(s["matched_trials"] - s["agreeing"] for s in strata) > 0
    assert all(f[mjwarp.BACKEND] == "success" and f["engine"] != "success" for f in flips)
    assert all(f["stratum"] in ("quasi_static", "snap", "degenerate") and f["at_scan_edge"] in (True, False)
               for f in flips)
    assert study["pairs"][0]["xc_max_differences"]


def test_bench_prints_rates_batch_and_the_c_ratio_of_one_run():
    _need_mjwarp()
    from compliant_grasp.sim.mjwarp.bench import bench

    out = bench(batch=8, control_steps=5)
    assert out["batch_size"] == 8 and out["impl"] == "mjwarp"
    assert out["steps_per_s"] > 0 and out["c_steps_per_s"] > 0 and out["raw_steps_per_s"] > 0
    assert out["mjwarp_over_c"] == pytest.approx(out["steps_per_s"] / out["c_steps_per_s"])
    assert 0 < out["running_share"] <= 1
    assert out["gpu"].startswith("measured" if out["device"] != "cpu" else "not measured")
