"""A fixed top-down orthographic camera that frames the whole push, and projection to pixels.

The scene lies in the plane z = 0 with the approach direction +y pointing up in
the image and +x to the right. MuJoCo's free orthographic camera takes its view
height [l] from the model's ``vis.global_.fovy``, so :func:`apply` sets that on
the model it renders (with the offscreen buffer size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import ParameterError


@dataclass(frozen=True)
class Framing:
    """The world rectangle shown in every frame.

    centre: (x, y) of the view's centre [l].
    height: world height of the view [l]; the width follows from the aspect ratio.
    """

    centre: tuple[float, float]
    height: float


def frame_points(points, aspect: float, margin: float = 0.08) -> Framing:
    """The smallest view of the given aspect (width / height) containing points, shape (n, 2) [l].

    margin: fraction of the larger extent added on every side.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) == 0:
        raise ParameterError("frame_points needs at least one finite point")
    if not (np.isfinite(aspect) and aspect > 0):
        raise ParameterError(f"aspect={aspect!r} is out of range; valid: aspect > 0")
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.maximum(hi - lo, 1e-3)
    pad = margin * float(span.max())
    height = max(span[1] + 2 * pad, (span[0] + 2 * pad) / aspect)
    centre = (lo + hi) / 2
    return Framing((float(centre[0]), float(centre[1])), float(height))


def clear_top(framing: Framing, fraction: float) -> Framing:
    """The framing grown upwards so its content fills the image below a top band of fraction of its height
    (where the caption goes)."""
    if not 0.0 <= fraction < 0.9:
        raise ParameterError(f"fraction={fraction!r} is out of range; valid: 0 <= fraction < 0.9")
    height = framing.height / (1.0 - fraction)
    return Framing((framing.centre[0], framing.centre[1] + (height - framing.height) / 2), height)


def circle_points(cx: float, cy: float, r: float, n: int = 16) -> np.ndarray:
    """n points on a circle, shape (n, 2), for framing round things."""
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=-1)


def apply(model, framing: Framing, width: int, height: int) -> None:
    """Prepare a compiled model for this framing: orthographic view height and an offscreen buffer
    large enough for width x height pixels (raised, never lowered)."""
    model.vis.global_.fovy = framing.height
    model.vis.global_.orthographic = 1
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), int(width))
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), int(height))


def make_camera(framing: Framing, distance: float = 10.0):
    """A free orthographic MjvCamera looking down -z at the framing's centre, +y up in the image."""
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (framing.centre[0], framing.centre[1], 0.0)
    cam.distance = distance
    cam.azimuth = 90.0
    cam.elevation = -90.0
    cam.orthographic = 1
    return cam


def to_pixels(framing: Framing, points, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (column, row) of world points, shape (n, 2) -> (n, 2), from the framing
    alone (what :func:`project` gives for the camera of :func:`make_camera`)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    view_w = framing.height * width / height
    col = (p[:, 0] - framing.centre[0]) / view_w * width + width / 2
    row = (framing.centre[1] - p[:, 1]) / framing.height * height + height / 2
    return np.stack([col, row], axis=-1)


def project(scene, points, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (column, row) of world points, shape (n, 3) -> (n, 2), for an
    orthographic scene camera (the camera the last ``update_scene`` set up).

    Pixel (c, r) covers [c, c + 1) x [r, r + 1); row 0 is the top of the image.
    """
    import mujoco

    cam = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
    if not cam.orthographic:
        raise ParameterError("project handles orthographic cameras only")
    pos, fwd, up = (np.asarray(v, dtype=float) for v in (cam.pos, cam.forward, cam.up))
    right = np.cross(fwd, up)
    v = np.asarray(points, dtype=float).reshape(-1, 3) - pos
    half_h = (cam.frustum_top - cam.frustum_bottom) / 2
    half_w = cam.frustum_width / 2 if cam.frustum_width > 0 else half_h * width / height
    col = (v @ right - cam.frustum_center + half_w) / (2 * half_w) * width
    row = (cam.frustum_top - v @ up) / (2 * half_h) * height
    return np.stack([col, row], axis=-1)
