"""The generated MJCF matches problem.md sections 1 and 7."""

import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from compliant_grasp.models import EngineOptions, Finger, FingerDesign, GraspObject, ParameterError, Scenario
from compliant_grasp.models.geometry import right_finger_points
from compliant_grasp.models.mjcf import build_model, write_model

REPO = Path(__file__).resolve().parents[1]
DESIGNS = [FingerDesign(25, 45, 0.1), FingerDesign(10, 25, 1.0), FingerDesign(0, 90, 10.0), FingerDesign(60, 0, 1.0),
           FingerDesign(45, 45, 0.1)]


def _site(model, data, name):
    return data.site_xpos[model.site(name).id][:2]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"{d.phi1_deg:g}-{d.phi2_deg:g}-{d.k_ratio:g}")
def test_rest_geometry_matches_formulas(design):
    """Joint 2 and tip of both fingers at rest equal problem.md section 1's formulas (left = mirror) to 1e-9."""
    model = build_model(design, GraspObject(0.5, 0.3), Scenario())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    joint2, tip = right_finger_points(design)
    for side, sign in (("right", 1.0), ("left", -1.0)):
        j2_world = data.xpos[model.body(f"{side}_link2").id][:2]
        np.testing.assert_allclose(j2_world, [sign * joint2[0], joint2[1]], atol=1e-9)
        np.testing.assert_allclose(_site(model, data, f"{side}_tip_site"), [sign * tip[0], tip[1]], atol=1e-9)


@pytest.mark.parametrize("th", [(-0.2, 0.3), (0.1, -0.4)])
def test_deflected_geometry_matches_formulas(th):
    """qpos of joint 1 and 2 are th1 and th2 for both fingers."""
    design = DESIGNS[0]
    model = build_model(design, GraspObject(0.5, 0.3), Scenario())
    data = mujoco.MjData(model)
    for side in ("right", "left"):
        data.joint(f"{side}_joint1").qpos = th[0]
        data.joint(f"{side}_joint2").qpos = th[1]
    mujoco.mj_forward(model, data)
    _, tip = right_finger_points(design, *th)
    np.testing.assert_allclose(_site(model, data, "right_tip_site"), tip, atol=1e-9)
    np.testing.assert_allclose(_site(model, data, "left_tip_site"), [-tip[0], tip[1]], atol=1e-9)


def test_stiffness_ratio_and_spring_reference():
    design = FingerDesign(25, 45, 0.1, k2=2.0)
    model = build_model(design, GraspObject(0.9, 0.4), Scenario())
    for side in ("right", "left"):
        j1, j2 = model.joint(f"{side}_joint1"), model.joint(f"{side}_joint2")
        assert j1.stiffness[0] == pytest.approx(0.2, rel=1e-12)
        assert j2.stiffness[0] == pytest.approx(2.0, rel=1e-12)
        # the spring reference is the rest pose, which is qpos0 = 0
        assert model.qpos_spring[j1.qposadr[0]] == 0.0 and model.qpos0[j1.qposadr[0]] == 0.0
        assert model.qpos_spring[j2.qposadr[0]] == 0.0
    data = mujoco.MjData(model)
    data.joint("right_joint1").qpos = 0.1
    data.joint("right_joint2").qpos = -0.3
    mujoco.mj_forward(model, data)
    dof1, dof2 = model.joint("right_joint1").dofadr[0], model.joint("right_joint2").dofadr[0]
    assert data.qfrc_spring[dof1] == pytest.approx(-0.2 * 0.1, rel=1e-12)
    assert data.qfrc_spring[dof2] == pytest.approx(-2.0 * -0.3, rel=1e-12)


def test_joint1_range_stops_at_the_face():
    """Pushing joint 1 outward with a torque far above its spring stops it at a1 = 0 (soft limit, 0.5 deg)."""
    design = FingerDesign(30, 30, 1.0)
    model = build_model(design, GraspObject(0.5, 3.0), Scenario())
    assert model.joint("right_joint1").range[0] == pytest.approx(-design.phi1, abs=1e-12)
    data = mujoco.MjData(model)
    dof = model.joint("right_joint1").dofadr[0]
    for _ in range(2000):
        data.qfrc_applied[dof] = -5.0
        mujoco.mj_step(model, data)
    a1 = design.phi1 + data.joint("right_joint1").qpos[0]
    assert abs(a1) < math.radians(0.5)
    assert data.efc_type.tolist().count(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT) == 1


@pytest.mark.parametrize("pose", [(0.2, 0.0, 0.0), (-0.3, 0.4, 0.5), (0.1, -0.2, 1.2)])
def test_capsule_object_distance_is_line_circle_distance(pose):
    """mj_geomDistance(link capsule, object) equals the distance from the segment to a circle of radius r."""
    th1, th2, xc = pose
    design, r = DESIGNS[0], 0.5
    engine = EngineOptions()
    model = build_model(design, GraspObject(r, xc), Scenario(), engine, object_y=2.4)
    data = mujoco.MjData(model)
    data.joint("right_joint1").qpos = th1
    data.joint("right_joint2").qpos = th2
    mujoco.mj_forward(model, data)
    joint2, tip = right_finger_points(design, th1, th2)
    centre = np.array([xc, 2.4])
    for geom, (a, b) in (("right_link1", (np.zeros(2), joint2)), ("right_link2", (joint2, tip))):
        u = b - a
        s = np.clip(np.dot(centre - a, u) / np.dot(u, u), 0.0, 1.0)
        expected = np.linalg.norm(centre - (a + s * u)) - r
        fromto = np.zeros(6)
        got = mujoco.mj_geomDistance(model, data, model.geom(geom).id, model.geom("object").id, 10.0, fromto)
        assert got == pytest.approx(expected, abs=1e-9)


def test_compiles_and_steps_one_second_without_warning():
    model = build_model(DESIGNS[0], GraspObject(0.9, 0.4), Scenario())
    data = mujoco.MjData(model)
    data.ctrl[model.actuator("base_drive").id] = 0.05
    mujoco.mj_step(model, data, nstep=int(round(1.0 / model.opt.timestep)))
    assert all(w.number == 0 for w in data.warning)
    assert np.isfinite(data.qpos).all()


def test_object_must_exceed_capsule_radius():
    with pytest.raises(ParameterError, match="GraspObject.r=0.005"):
        build_model(DESIGNS[0], GraspObject(0.005, 0.0), Scenario())


def test_single_finger_model_has_one_finger():
    model = build_model(DESIGNS[0], GraspObject(0.9, 0.4), Scenario(), fingers=(Finger.RIGHT,))
    assert model.njnt == 3 and model.npair == 3


def test_write_model_loads_and_scene_includes_it(tmp_path):
    paths = write_model(DESIGNS[0], GraspObject(0.9, 0.4), Scenario(), tmp_path / "m.xml")
    assert [p.name for p in paths] == ["m.xml", "scene.xml"]
    model = mujoco.MjModel.from_xml_path(str(paths[1]))
    direct = build_model(DESIGNS[0], GraspObject(0.9, 0.4), Scenario())
    assert model.nbody == direct.nbody and model.npair == direct.npair
    np.testing.assert_array_equal(model.jnt_range, direct.jnt_range)
    assert "Why each physics option has its value" in paths[0].read_text()


def test_committed_xml_is_not_stale(tmp_path):
    """Regenerating models/xml/ with the documented command gives the committed files byte for byte."""
    out = tmp_path / "paper_optimum.xml"
    cmd = [sys.executable, "-m", "compliant_grasp.analysis.cli", "model", "--phi1", "25", "--phi2", "45",
           "--k-ratio", "0.1", "--r", "0.9", "--xc", "0.4", "-o", str(out)]
    subprocess.run(cmd, check=True, capture_output=True)
    for name in ("paper_optimum.xml", "scene.xml"):
        committed = (REPO / "models" / "xml" / name).read_text()
        assert (tmp_path / name).read_text() == committed, f"models/xml/{name} is stale: rerun compliant-grasp model"
