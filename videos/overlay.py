"""Extra geoms drawn into a rendered scene: the analytic ghost finger, contact points, force arrows.

All take world points [l] in the plane z = 0 and lift them by ``z`` towards the
top-down camera, so they are drawn over the engine's geoms without changing
where they appear in the image. Each call appends to ``scene.geoms`` after
``Renderer.update_scene`` and before ``Renderer.render``.
"""

from __future__ import annotations

import numpy as np

from compliant_grasp.models import FingerDesign, mirror_x, right_finger_points

GHOST_RGBA = (0.05, 0.85, 1.0, 0.4)  # translucent cyan: the analytic finger
CONTACT_RGBA = (1.0, 0.85, 0.0, 1.0)  # yellow dots: the engine's contact points
FORCE_RGBA = (1.0, 0.2, 0.6, 1.0)  # magenta arrows: the engine's contact forces on the finger
BACKDROP_RGBA = (0.93, 0.93, 0.9, 1.0)  # the page the scene is drawn on (MuJoCo clears to black)


def _next_geom(scene):
    if scene.ngeom >= scene.maxgeom:
        raise RuntimeError(f"the scene is full ({scene.maxgeom} geoms); raise Renderer(max_geom=...)")
    geom = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return geom


def _lift(p, z):
    return np.array([float(p[0]), float(p[1]), z], dtype=np.float64)


def _connector(scene, kind, width, p0, p1, rgba, z):
    import mujoco

    geom = _next_geom(scene)
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.zeros(9), np.asarray(rgba, dtype=np.float32))
    mujoco.mjv_connector(geom, kind, width, _lift(p0, z), _lift(p1, z))
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR


def add_capsule(scene, p0, p1, radius: float, rgba, z: float = 0.05) -> None:
    """A capsule of radius [l] from p0 to p1 (each (2,) [l])."""
    import mujoco

    _connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, p0, p1, rgba, z)


def add_arrow(scene, p0, p1, width: float, rgba, z: float = 0.06) -> None:
    """An arrow from p0 to p1 (each (2,) [l]) of shaft width [l]."""
    import mujoco

    _connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, width, p0, p1, rgba, z)


def add_sphere(scene, p, radius: float, rgba, z: float = 0.07) -> None:
    """A sphere of radius [l] centred at p ((2,) [l])."""
    import mujoco

    geom = _next_geom(scene)
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, radius), _lift(p, z),
                        np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR


def add_backdrop(scene, centre, half_size: float, rgba=BACKDROP_RGBA, z: float = -0.5) -> None:
    """A flat square of half_size [l] under the scene at centre ((2,) [l]), filling the view."""
    import mujoco

    geom = _next_geom(scene)
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, np.array([half_size, half_size, 0.01]), _lift(centre, z),
                        np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR


def ghost_points(design: FingerDesign, th1: float, th2: float, base, left: bool) -> np.ndarray:
    """Base, joint 2 and tip of a finger at deflections th1, th2 [rad], shape (3, 2) [l].

    base: the world position of the finger's base joint, (2,) [l]; a left
    finger is the right one mirrored in the line x = base x.
    """
    joint2, tip = right_finger_points(design, th1, th2)
    pts = np.stack([np.zeros(2), joint2, tip])
    if left:
        pts = mirror_x(pts)
    return pts + np.asarray(base, dtype=float)[:2]


def add_ghost(scene, points, radius: float, rgba=GHOST_RGBA) -> None:
    """The two links of a ghost finger through points (base, joint 2, tip), shape (3, 2) [l]."""
    add_capsule(scene, points[0], points[1], radius, rgba)
    add_capsule(scene, points[1], points[2], radius, rgba)
