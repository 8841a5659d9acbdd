"""Grasp videos: an engine trial rendered offscreen, with the analytic finger drawn as a ghost.

:func:`render_trial` runs one engine trial (both fingers, recorded), the
analytic solver on the same trial, and renders the push in the world frame
(the object fixed, the grasper advancing along +y) from a fixed top-down
orthographic camera, sampled so the video lasts ``seconds`` plus a hold on the
final frame that shows both backends' outcomes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.models.mjcf import build_model, start_height
from compliant_grasp.models import (
    TWO_POINT, ClosureReading, EngineOptions, Finger, FingerDesign, FingersOption, GraspObject, Outcome,
    ParameterError, Scenario, TrialResult,
)

from . import camera, overlay
from .caption import Captioner
from .gl import RenderError, check_backend, default_backend, use_backend
from .replay import FINGERS, EngineTrack, frame_heights, path_pose, push_window
from .writer import check_output, write_video

GHOST_RADIUS = 0.03  # [l]: wider than the engine's capsules, so the engine finger shows inside it
ARROW_LENGTH = 0.3  # [l]: a typical contact force (the 75th percentile of the video) is drawn this long
CONTACT_RADIUS = 0.035  # [l]
OBJECT_RGBA = (0.95, 0.62, 0.3, 0.85)
FACE_RGBA = (0.3, 0.3, 0.3, 1.0)
FINGER_RGBA = (0.1, 0.12, 0.45, 1.0)  # dark navy: the engine's finger, inside the cyan ghost


@dataclass(frozen=True)
class Rendered:
    """A written video.

    heights: the object's centre height in the grasper frame at each frame, shape (frames,) [l].
    ghosts: the analytic fingers' base, joint 2 and tip in the world at each frame,
        shape (frames, 2, 3, 2) [l] (right, left; NaN with the ghost off).
    framing: the camera's view (for projecting world points to pixels).
    seconds: wall time of the whole render, engine and solver included [s].
    """

    path: Path
    frames: int
    width: int
    height: int
    fps: float
    engine: TrialResult
    analytic: TrialResult | None
    heights: np.ndarray = field(repr=False)
    ghosts: np.ndarray = field(repr=False)
    framing: camera.Framing = field(repr=False)
    final_frame: np.ndarray = field(repr=False)
    seconds: float = 0.0

    @property
    def engine_outcome(self) -> Outcome | None:
        return self.engine.outcome

    @property
    def analytic_outcome(self) -> Outcome | None:
        return self.analytic.outcome if self.analytic is not None else None


def check_size(width, height, fps, seconds, hold_seconds) -> None:
    """Fail fast on a bad frame size or timing, naming the argument and its range."""
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, int) or not 16 <= v <= 4096:
            raise ParameterError(f"{name}={v!r} is out of range; valid: an integer 16 <= {name} <= 4096 [px]")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1 <= fps <= 120):
        raise ParameterError(f"fps={fps!r} is out of range; valid: 1 <= fps <= 120")
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds * fps >= 2 and seconds <= 60):
        raise ParameterError(f"seconds={seconds!r} is out of range; valid: 2 / fps <= seconds <= 60")
    if not (isinstance(hold_seconds, (int, float)) and math.isfinite(hold_seconds) and 0 <= hold_seconds <= 10):
        raise ParameterError(f"hold_seconds={hold_seconds!r} is out of range; valid: 0 <= hold_seconds <= 10")


def _outcome_text(result: TrialResult | None) -> str:
    if result is None:
        return "-"
    outcome, finger = result.outcome_under(result.reading)
    if outcome is None:
        return f"error ({result.message[:48]})"
    return f"{outcome.value} ({finger.value})"


def _deg(angle_rad: float) -> float:
    """Degrees rounded to 0.1 for the caption, without a '-0.0'."""
    return round(math.degrees(angle_rad), 1) + 0.0


def _caption(design, obj, scenario, reading, y, rows, final, engine, analytic) -> list[str]:
    """The caption lines of one frame."""
    head = (f"phi1 {design.phi1_deg:g}  phi2 {design.phi2_deg:g}  k1/k2 {design.k_ratio:g}  "
            f"r {obj.r:g}  xc {obj.xc:g}  mu {scenario.mu:g}  closure {reading.name}")
    lines = [head, f"travel y {y:+.3f} l   (cyan: analytic ghost, yellow: contacts, magenta: force on finger)"]
    for finger, (e, a) in rows.items():
        lines.append(f"{finger.value:<5} engine   th1 {_deg(e[0]):+6.1f}  th2 {_deg(e[1]):+6.1f} deg  {e[2].value}")
        if a is not None:
            lines.append(f"{'':<5} analytic th1 {_deg(a[0]):+6.1f}  th2 {_deg(a[1]):+6.1f} deg  {a[2].value}")
    if final:
        lines.append(f"outcome  engine: {_outcome_text(engine)}   analytic: {_outcome_text(analytic)}")
    return lines


class _Stage:
    """The two-finger engine model posed frame by frame from the single-finger tracks."""

    def __init__(self, design, obj, scenario, options):
        self.model = build_model(design, obj, scenario, options)
        self.data = mujoco.MjData(self.model)
        self.object_y = start_height(design, obj, options)
        self._slide = self.model.joint("base_slide")
        self._joints = {f: (self.model.joint(f"{f.value}_joint1"), self.model.joint(f"{f.value}_joint2"))
                        for f in FINGERS}
        self._object = self.model.geom("object").id
        self._restyle()

    def _restyle(self) -> None:
        """Flat, bright lighting and high-contrast colours for a top-down view (rendering only)."""
        m = self.model
        m.vis.headlight.ambient[:] = 0.6
        m.vis.headlight.diffuse[:] = 0.4
        m.vis.headlight.specular[:] = 0.0
        m.geom_rgba[self._object] = OBJECT_RGBA
        m.geom_rgba[m.geom("face").id] = FACE_RGBA
        for f in FINGERS:
            for link in ("link1", "link2"):
                m.geom_rgba[m.geom(f"{f.value}_{link}").id] = FINGER_RGBA

    def base_y(self, yc: float) -> float:
        """The base's world y when the object's centre is at yc in the grasper frame [l]."""
        return self.object_y - yc

    def pose(self, yc: float, tracks: dict, base_speed: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Set the state at centre height yc, the base moving at base_speed [l/s]; returns the contacts
        as (point (2,), force on the finger or face (2,)) in the world [l], [k2/l]."""
        import mujoco

        m, d = self.model, self.data
        d.qpos[:] = m.qpos0
        d.qvel[:] = 0.0
        d.qpos[self._slide.qposadr[0]] = self.base_y(yc)
        for f, (j1, j2) in self._joints.items():
            th1, th2, w1, w2 = tracks[f].at(yc)
            d.qpos[j1.qposadr[0]], d.qpos[j2.qposadr[0]] = th1, th2
            d.qvel[j1.dofadr[0]], d.qvel[j2.dofadr[0]] = w1, w2
        d.qvel[self._slide.dofadr[0]] = base_speed
        mujoco.mj_forward(m, d)
        out, wrench = [], np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, i, wrench)
            on_geom2 = c.frame.reshape(3, 3).T @ wrench[:3]  # geom1 pushes geom2 along +normal
            on_other = -on_geom2 if c.geom2 == self._object else on_geom2
            out.append((np.array(c.pos[:2]), on_other[:2].copy()))
        return out


def _engine_run(design, obj, scenario, options, reading, fingers):
    """The engine trial and each finger's joint-state track from its recorded path."""
    result = sim.run_trial(design, obj, scenario, reading=reading, fingers=fingers, options=options)
    return result, {f: EngineTrack.from_result(getattr(result, f.value), scenario.push_speed) for f in FINGERS}


def _analytic_run(design, obj, scenario, reading, fingers):
    return solver.run_trial(design, obj, scenario, reading=reading, fingers=fingers)


def render_trial(design: FingerDesign, obj: GraspObject, path, scenario: Scenario | None = None, *,
                 options: EngineOptions | None = None, reading: ClosureReading = TWO_POINT,
                 fingers: FingersOption = FingersOption.INDEPENDENT, fps: float = 30, width: int = 640,
                 height: int = 480, gl: str | None = None, ghost: bool = True, seconds: float = 4.0,
                 hold_seconds: float = 1.0) -> Rendered:
    """Render one engine trial to path (.mp4 or .gif) and return what was written.

    The video has ``round(seconds * fps)`` frames evenly spaced in travel over
    the push, then ``round(hold_seconds * fps)`` copies of the last state
    captioned with both backends' outcomes. ghost=False skips the analytic solver.
    gl: 'egl' or 'osmesa' (default: MUJOCO_GL if it names one, else egl).
    Raises ParameterError on bad arguments (before any work), RenderError when
    offscreen GL cannot start.
    """
    t0 = time.perf_counter()
    scenario = scenario or Scenario()
    options = options or EngineOptions()
    check_size(width, height, fps, seconds, hold_seconds)
    gl = check_backend(gl or default_backend())
    path = check_output(path, width, height)
    options.check_object(obj)
    use_backend(gl)

    engine, tracks = _engine_run(design, obj, scenario, options, reading, fingers)
    analytic = _analytic_run(design, obj, scenario, reading, fingers) if ghost else None
    stage = _Stage(design, obj, scenario, options)
    deciding = [engine.deciding] + ([analytic.deciding] if analytic is not None else [])
    start_yc, end_yc = push_window(deciding, [engine.right, engine.left], stage.object_y)
    push_n, hold_n = int(round(seconds * fps)), int(round(hold_seconds * fps))
    heights = frame_heights(start_yc, end_yc, push_n, hold_n)

    ghosts = np.full((len(heights), 2, 3, 2), np.nan)
    fingers_pts = np.zeros_like(ghosts)
    rows, contacts = [], []
    for k, yc in enumerate(heights):
        base = (0.0, stage.base_y(yc))
        row = {}
        for j, f in enumerate(FINGERS):
            e = tracks[f].at(yc)[:2] + (path_pose(getattr(engine, f.value), yc)[2],)
            fingers_pts[k, j] = overlay.ghost_points(design, e[0], e[1], base, left=f is Finger.LEFT)
            a = None
            if analytic is not None:
                a = path_pose(getattr(analytic, f.value), yc)
                ghosts[k, j] = overlay.ghost_points(design, a[0], a[1], base, left=f is Finger.LEFT)
            row[f] = (e, a)
        rows.append(row)
        contacts.append(stage.pose(yc, tracks, scenario.push_speed))

    captioner = Captioner(width, height)
    n_lines = 3 + len(FINGERS) * (1 if analytic is None else 2)
    framing = camera.clear_top(_framing(obj, stage, heights, np.concatenate([fingers_pts, ghosts]), width / height),
                               min(0.5, captioner.band_height(n_lines) / height))
    forces = [float(np.linalg.norm(fv)) for cs in contacts for _, fv in cs]
    # the typical force sets the scale: the final (limit or two-point) forces can be far larger
    typical = float(np.percentile(forces, 75)) if forces else 0.0
    scale = ARROW_LENGTH / typical if typical > 0 else 0.0
    first_yc = max((f.first_contact_yc for f in (engine.right, engine.left) if math.isfinite(f.first_contact_yc)),
                   default=start_yc)

    import mujoco

    camera.apply(stage.model, framing, width, height)
    cam = camera.make_camera(framing)
    option = mujoco.MjvOption()
    option.geomgroup[:] = 1  # the model's collision geoms (group 3) are its only geoms
    frames = []
    try:
        renderer = mujoco.Renderer(stage.model, height, width)
    except Exception as e:
        raise RenderError(f"offscreen rendering with MUJOCO_GL={gl} failed to start: {type(e).__name__}: {e}") from e
    with renderer:
        for k, yc in enumerate(heights):
            stage.pose(yc, tracks, scenario.push_speed)
            renderer.update_scene(stage.data, cam, option)
            overlay.add_backdrop(renderer.scene, framing.centre, framing.height * width / height)
            if analytic is not None:
                for j in range(2):
                    overlay.add_ghost(renderer.scene, ghosts[k, j], GHOST_RADIUS)
            for point, force in contacts[k]:
                overlay.add_sphere(renderer.scene, point, CONTACT_RADIUS, overlay.CONTACT_RGBA)
                length = scale * float(np.linalg.norm(force))
                if length > 2 * CONTACT_RADIUS:
                    tip = point + force * min(length, 2 * ARROW_LENGTH) / float(np.linalg.norm(force))
                    overlay.add_arrow(renderer.scene, point, tip, 0.012, overlay.FORCE_RGBA)
            final = k >= push_n
            lines = _caption(design, obj, scenario, reading, first_yc - yc, rows[k], final, engine, analytic)
            frames.append(captioner.burn(renderer.render(), lines))
    write_video(path, frames, fps)
    return Rendered(path, len(frames), width, height, float(fps), engine, analytic, heights, ghosts, framing,
                    frames[-1], time.perf_counter() - t0)


def _framing(obj, stage, heights, finger_points, aspect) -> camera.Framing:
    """A view holding the object, the face's middle and every finger point of the push (engine and
    ghost, shape (..., 2) [l]), from the first frame to the last."""
    pts = [camera.circle_points(obj.xc, stage.object_y, obj.r), finger_points.reshape(-1, 2)]
    for yc in (heights[0], heights[-1]):
        pts.append(np.array([[0.0, stage.base_y(yc)]]))
    return camera.frame_points(np.vstack(pts), aspect)
