"""The top-down camera: framing, projection to pixels, and overlay geoms landing where projected.

Rendered against a small model built here with MjSpec (a face and a cylinder),
so the camera and overlays are checked without the engine driver.
"""

import numpy as np
import pytest

from compliant_grasp.models import FingerDesign, ParameterError
from compliant_grasp.videos import camera, overlay
from compliant_grasp.videos.gl import use_backend

W, H = 240, 180


@pytest.fixture(scope="module")
def scene_model():
    use_backend("egl")
    import mujoco

    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="object", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.3, 0.05, 0],
                            pos=[0.8, 1.2, 0], rgba=[0.8, 0.1, 0.1, 1])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_frame_points_contains_every_point_with_margin():
    pts = np.array([[-1.0, 0.0], [2.0, 0.2], [0.3, 2.0]])
    f = camera.frame_points(pts, aspect=W / H, margin=0.1)
    half_h, half_w = f.height / 2, f.height * W / H / 2
    pad = 0.1 * 3.0
    assert np.all(np.abs(pts[:, 0] - f.centre[0]) <= half_w - pad + 1e-12)
    assert np.all(np.abs(pts[:, 1] - f.centre[1]) <= half_h - pad + 1e-12)
    # the binding extent (x here: 3 + two margins, over the aspect 4/3) fixes the height
    assert f.height == pytest.approx((3.0 + 2 * pad) / (W / H), abs=1e-12)


def test_frame_points_rejects_empty_input():
    with pytest.raises(ParameterError, match="at least one finite point"):
        camera.frame_points(np.full((2, 2), np.nan), aspect=1.0)


def test_projection_matches_where_the_renderer_draws(scene_model):
    import mujoco

    model, data = scene_model
    framing = camera.Framing((0.5, 1.0), 2.0)
    camera.apply(model, framing, W, H)
    with mujoco.Renderer(model, H, W) as r:
        r.update_scene(data, camera.make_camera(framing))
        img = r.render()
        centre = camera.project(r.scene, [[0.8, 1.2, 0.0]], W, H)[0]
        corners = np.array([[-0.4, 0.1], [1.7, 2.3], [0.5, 1.0]])
        np.testing.assert_allclose(camera.to_pixels(framing, corners, W, H),
                                   camera.project(r.scene, np.c_[corners, np.zeros(3)], W, H), atol=1e-3)
    red = (img[..., 0] > 120) & (img[..., 1] < 60) & (img[..., 2] < 60)
    rows, cols = np.nonzero(red)
    # pixel indices are the floor of the continuous coordinate: their mean sits half a pixel lower
    assert cols.mean() + 0.5 == pytest.approx(centre[0], abs=0.6)
    assert rows.mean() + 0.5 == pytest.approx(centre[1], abs=0.6)
    # the disc's radius 0.3 l in a 2 l-high view of 180 px is 27 px
    assert (cols.max() - cols.min() + 1) / 2 == pytest.approx(0.3 / 2.0 * H, abs=1.5)


def test_offscreen_buffer_is_raised_not_lowered(scene_model):
    model, _ = scene_model
    camera.apply(model, camera.Framing((0.0, 0.0), 1.0), 2000, 10)
    assert model.vis.global_.offwidth == 2000
    assert model.vis.global_.offheight >= 10
    before = model.vis.global_.offheight
    camera.apply(model, camera.Framing((0.0, 0.0), 1.0), 10, 10)
    assert model.vis.global_.offwidth == 2000 and model.vis.global_.offheight == before


def test_ghost_capsules_appear_at_the_projected_finger(scene_model):
    import mujoco

    model, data = scene_model
    design = FingerDesign(25.0, 45.0, 0.1)
    right = overlay.ghost_points(design, -0.2, 0.3, (0.0, 0.0), left=False)
    left = overlay.ghost_points(design, 0.0, 0.0, (0.0, 0.0), left=True)
    framing = camera.frame_points(np.vstack([right, left]), W / H)
    camera.apply(model, framing, W, H)
    with mujoco.Renderer(model, H, W) as r:
        r.update_scene(data, camera.make_camera(framing))
        overlay.add_backdrop(r.scene, framing.centre, framing.height * 2)
        overlay.add_ghost(r.scene, right, 0.03)
        img = r.render()
        # the middle of each link, and a point well away from every link
        probes = np.array([(right[0] + right[1]) / 2, (right[1] + right[2]) / 2, [0.0, 1.5]])
        px = camera.project(r.scene, np.c_[probes, np.zeros(3)], W, H)
    colours = [img[int(row), int(col)].astype(int) for col, row in px]
    for c in colours[:2]:  # cyan over the light backdrop: blue and green well above red
        assert c[2] - c[0] > 45 and c[1] - c[0] > 45, c
    backdrop = colours[2]
    assert abs(backdrop[0] - backdrop[2]) < 30 and backdrop.min() > 150, backdrop
    # the left ghost was not drawn: its link-2 midpoint shows the backdrop
    with mujoco.Renderer(model, H, W) as r:
        r.update_scene(data, camera.make_camera(framing))
        overlay.add_backdrop(r.scene, framing.centre, framing.height * 2)
        img2 = r.render()
        col, row = camera.project(r.scene, [[*((right[1] + right[2]) / 2), 0.0]], W, H)[0]
    assert abs(int(img2[int(row), int(col)][0]) - int(img2[int(row), int(col)][2])) < 30


def test_ghost_points_mirror_the_left_finger():
    design = FingerDesign(30.0, 40.0, 1.0)
    right = overlay.ghost_points(design, -0.1, 0.2, (0.5, 2.0), left=False)
    left = overlay.ghost_points(design, -0.1, 0.2, (0.5, 2.0), left=True)
    np.testing.assert_allclose(left[:, 0] - 0.5, -(right[:, 0] - 0.5), atol=1e-12)
    np.testing.assert_allclose(left[:, 1], right[:, 1], atol=1e-12)
    np.testing.assert_allclose(right[0], [0.5, 2.0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(right[2] - right[1]), 1.0, atol=1e-12)
