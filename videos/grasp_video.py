"""The grasp video (problem.md section 8): the push to the stop, the close, and the compliant hold in its
weakest direction with the disturbance drawn as an arrow, in the grasper frame from the top.

:func:`render_grasp` replays :func:`compliant_grasp.sim.grasp_trace.trace_grasp` (the simulations that made
the result) on the compliant hold's two-finger model and writes the frames with the usual caption.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from compliant_grasp import sim
from compliant_grasp.models import (
    EngineOptions, Finger, FingerDesign, GraspObject, GraspOptions, GraspResult, ParameterError, Scenario,
)
from compliant_grasp.sim.grasp_phases import JOINTS, phase_model
from compliant_grasp.sim.grasp_trace import trace_grasp

from . import camera, overlay
from .caption import Captioner
from .gl import RenderError, check_backend, default_backend, use_backend
from .render import FACE_RGBA, FINGER_RGBA, OBJECT_RGBA, check_size
from .writer import check_output, write_video

DISTURBANCE_RGBA = (0.85, 0.1, 0.1, 1.0)
ARROW_PER_FORCE = 0.15  # [l per grip_torque / l]: the disturbance arrow's length
ARROW_Z = 0.5  # [l]: above the object (its cylinder spans |z| <= 0.2), so the arrow shows from the top
PHASE_SHARES = (0.4, 0.25, 0.35)  # of the video's frames: push, close, hold


@dataclass(frozen=True)
class RenderedGrasp:
    path: Path
    frames: int
    result: GraspResult


def _pick(states: np.ndarray, n: int) -> np.ndarray:
    return states[np.linspace(0, len(states) - 1, max(1, n)).round().astype(int)]


def _caption(result: GraspResult, phase: str, force: float | None) -> list[str]:
    d, o, s = result.design, result.obj, result.scenario
    h = result.hold
    head = (f"phi1 {d.phi1_deg:g}  phi2 {d.phi2_deg:g}  k1/k2 {d.k_ratio:g}  r {o.r:g}  xc {o.xc:g}  mu {s.mu:g}  "
            f"{result.finger.value} finger's push: {result.push_ending.value}")
    strength = "inf" if math.isinf(h.strength_min) else f"{h.strength_min:.2f}"
    lines = [head, f"phase: {phase}" + (f"   disturbance {force:.2f} grip_torque/l (red)" if force is not None else ""),
             f"rigid verdict {h.verdict.value}   compliant strength {strength} grip_torque/l"]
    return lines


def render_grasp(design: FingerDesign, obj: GraspObject, path, scenario: Scenario | None = None, *,
                 finger: Finger | None = None, options: EngineOptions | None = None,
                 grasp: GraspOptions | None = None, fps: float = 30, width: int = 640, height: int = 480,
                 gl: str | None = None, seconds: float = 6.0) -> RenderedGrasp:
    """Render the grasp test after one finger's push (default: the finger the trial is credited to, else the
    first grasp-tested one) to path (.mp4 or .gif). Raises ParameterError on bad arguments or where no push
    is grasp-tested, RenderError when offscreen GL cannot start."""
    scenario = scenario or Scenario()
    options = options or EngineOptions()
    grasp = grasp or GraspOptions()
    check_size(width, height, fps, seconds, 0.0)
    gl = check_backend(gl or default_backend())
    path = check_output(path, width, height)
    use_backend(gl)
    trial = sim.run_trial(design, obj, scenario, options=options)
    tested = [f for f in (trial.deciding.finger, Finger.RIGHT, Finger.LEFT)
              if getattr(trial, f.value).ending.value in ("two_point", "deflection_limit", "jammed")]
    if finger is not None:
        tested = [finger] if finger in tested else []
    if not tested:
        raise ParameterError("no grasp test to render: no push of this trial ended touching the object "
                             f"(right: {trial.right.ending.value}, left: {trial.left.ending.value})")
    try:
        trace = trace_grasp(trial, tested[0], options, grasp)
    except RuntimeError as err:
        raise ParameterError(f"the grasp test ended in an engine error: {err}") from None
    n = int(round(seconds * fps))
    parts = [(name, _pick(states, int(share * n)))
             for name, states, share in (("push to the stop", trace.push_states, PHASE_SHARES[0]),
                                         ("close", trace.close_states, PHASE_SHARES[1]))]
    hold_idx = np.linspace(0, len(trace.hold_states) - 1, max(1, int(PHASE_SHARES[2] * n))).round().astype(int)
    model = phase_model(design, obj.r, scenario, options, grasp, "compliant")
    _restyle(model)
    import mujoco

    data = mujoco.MjData(model)
    q = [int(model.joint(j).qposadr[0]) for j in ("object_x", "object_y", "object_turn", *JOINTS)]
    everything = np.vstack([trace.push_states, trace.close_states, trace.hold_states])
    pts = [everything[:, :2], *[camera.circle_points(x, y, obj.r) for x, y in everything[::50, :2]],
           _finger_points(design, everything[::25]), np.array([[0.0, 0.0]])]
    captioner = Captioner(width, height)
    framing = camera.clear_top(camera.frame_points(np.vstack(pts), width / height),
                               min(0.5, captioner.band_height(3) / height))
    camera.apply(model, framing, width, height)
    cam = camera.make_camera(framing)
    option = mujoco.MjvOption()
    option.geomgroup[:] = 1
    frames = []
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as e:
        raise RenderError(f"offscreen rendering with MUJOCO_GL={gl} failed to start: {type(e).__name__}: {e}") from e
    frame_list = [(name, s, None) for name, states in parts for s in states]
    frame_list += [("compliant hold, weakest direction", trace.hold_states[i], trace.hold_force[i]) for i in hold_idx]
    with renderer:
        for name, state, force in frame_list:
            data.qpos[q] = state
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, cam, option)
            overlay.add_backdrop(renderer.scene, framing.centre, framing.height * width / height)
            level = None
            if force is not None:
                level = float(np.linalg.norm(force)) / grasp.grip_torque
                if level > 0:
                    # from the object's rim outwards, so that the object does not hide it
                    unit = force / float(np.linalg.norm(force))
                    rim = state[:2] + obj.r * unit
                    tip = rim + level * ARROW_PER_FORCE * unit
                    # a shaft and a head: the disturbance on the object's centre
                    overlay.add_capsule(renderer.scene, rim, tip, 0.015, DISTURBANCE_RGBA, z=ARROW_Z)
                    overlay.add_sphere(renderer.scene, tip, 0.04, DISTURBANCE_RGBA, z=ARROW_Z)
            frames.append(captioner.burn(renderer.render(), _caption(trace.result, name, level)))
    write_video(path, frames, fps)
    return RenderedGrasp(path, len(frames), trace.result)


def _finger_points(design: FingerDesign, states: np.ndarray) -> np.ndarray:
    pts = [overlay.ghost_points(design, s[3 + 2 * k], s[4 + 2 * k], (0.0, 0.0), left=f is Finger.LEFT)
           for s in states for k, f in enumerate((Finger.RIGHT, Finger.LEFT))]
    return np.vstack(pts).reshape(-1, 2)


def _restyle(model) -> None:
    model.vis.headlight.ambient[:] = 0.6
    model.vis.headlight.diffuse[:] = 0.4
    model.vis.headlight.specular[:] = 0.0
    model.geom_rgba[model.geom("object").id] = OBJECT_RGBA
    model.geom_rgba[model.geom("face").id] = FACE_RGBA
    for f in ("right", "left"):
        for link in ("link1", "link2"):
            model.geom_rgba[model.geom(f"{f}_{link}").id] = FINGER_RGBA
