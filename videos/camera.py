"""A fixed top-down orthographic camera that frames the whole push, and projection to pixels.

The scene lies in the plane z = 0 with the approach direction +y pointing up in
the image and +x to the right. MuJoCo's free orthographic camera takes its view
height from the model's ``vis.global_.fovy``, read one of two ways depending on
the MuJoCo release: as the view height itself [l] (4.0), or as an angle [deg]
giving the perspective view height at the lookat point,
``2 distance tan(fovy / 2)`` (4.1). :func:`apply` sets the value that gives
the framing's height for a camera at :data:`DISTANCE` under the reading the
installed MuJoCo's own ``mjv_cameraFrustum`` confirms (with the offscreen
buffer size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import ParameterError

from .gl import RenderError

DISTANCE = 10.0  # [l]: the free camera's distance from its lookat point (sets the view height under fovy [deg])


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


def apply(model, framing: Framing, width: int, height: int, distance: float = DISTANCE) -> None:
    """Prepare a compiled model for this framing: orthographic view height for the camera of
    :func:`make_camera` at distance [l], and an offscreen buffer large enough for width x height
    pixels (raised, never lowered).

    Raises RenderError when neither reading of ``global/fovy`` gives the framing's height.
    """
    if not (np.isfinite(distance) and distance > 0):
        raise ParameterError(f"distance={distance!r} is out of range; valid: distance > 0 [l]")
    model.vis.global_.orthographic = 1
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), int(width))
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), int(height))
    _place_eye(model, framing, distance)
    cam = make_camera(framing, distance)
    candidates = (("a view height [l]", framing.height),
                  ("an angle [deg]", float(np.degrees(2.0 * np.arctan(framing.height / (2.0 * distance))))))
    shown = []
    for reading, fovy in candidates:
        model.vis.global_.fovy = fovy
        h = view_height(model, cam)
        if abs(h - framing.height) <= 1e-4 * framing.height:
            return
        shown.append(f"global/fovy = {fovy:.6g} as {reading} shows {h:.6g} l")
    raise RenderError(f"the orthographic free camera cannot be set to a view {framing.height:.6g} l high at "
                      f"distance {distance:.6g} l: " + "; ".join(shown))


def _place_eye(model, framing: Framing, distance: float) -> None:
    """Put the orthographic eye distance [l] above the framing's centre under either MuJoCo release.

    MuJoCo 4.0 puts the eye of an orthographic free camera at the camera's distance from its
    lookat point; 4.1 puts it behind the model's bounding sphere (``stat.center``, ``stat.extent``),
    ``|lookat - center| + 2 extent`` from the lookat point. A sphere of radius distance / 2 centred
    on the lookat point gives both the same eye, so the headlight's specular term (which follows
    the eye) shades the same, and the depth range (``vis.map.znear`` and ``zfar`` times the
    extent) follows the camera rather than the model's size. The statistic scales visualisation
    only; stepping does not read it.
    """
    model.stat.center[:] = (framing.centre[0], framing.centre[1], 0.0)
    model.stat.extent = distance / 2.0


def view_height(model, cam) -> float:
    """The world height [l] of the view of MjvCamera cam on model, from MuJoCo's own frustum."""
    import mujoco

    zver, zhor, zclip = (np.zeros(2, dtype=np.float32) for _ in range(3))
    mujoco.mjv_cameraFrustum(zver, zhor, zclip, model, cam)
    return float(zver[0] + zver[1])


def make_camera(framing: Framing, distance: float = DISTANCE):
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
