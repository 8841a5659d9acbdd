"""One grasp test replayed step by step, for the grasp video: the push to the stop, the close, and the
compliant hold in its weakest direction, each state in the grasper frame.

The states come from the same phase functions as :func:`.grasp.grasp_trials` (given a trace), so the video
shows the simulations that made the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import EngineOptions, Finger, GraspOptions, GraspResult, Status, TrialResult

from .grasp import _grasps_of, _run_chunk
from .grasp_phases import JOINTS, close, compliant_hold, phase_model, push_model, push_to_stop


@dataclass(frozen=True)
class GraspTrace:
    """A grasp test's states, one row per simulation step (arrays (steps, ...)).

    result: the grasp test. Each phase's ``*_states`` rows are (object x, object y, object turn,
    right th1, right th2, left th1, left th2) [l, rad] in the grasper frame.
    hold_force: the disturbance on the object in the hold, (steps, 2) [k2 / l];
    hold_direction: its direction's index in GraspOptions.angles (the weakest).
    timestep: the simulation step [s].
    """

    result: GraspResult
    push_states: np.ndarray
    close_states: np.ndarray
    hold_states: np.ndarray
    hold_force: np.ndarray
    hold_direction: int
    timestep: float


def trace_grasp(trial: TrialResult, finger: Finger, engine: EngineOptions | None = None,
                options: GraspOptions | None = None) -> GraspTrace:
    """The grasp test after one finger's push of an engine trial, with every step's state.

    Raises ValueError where that push is not grasp-tested (it did not end touching the object) and
    RuntimeError where the test ended in an engine error (its message).
    """
    engine = engine or EngineOptions()
    options = options or GraspOptions()
    items = [(trial, f, g) for f, g in _grasps_of(trial, engine) if f is finger]
    if not items:
        raise ValueError(f"the {finger.value} finger's push ended {getattr(trial, finger.value).ending.value}: "
                         "no grasp test")
    (result,) = _run_chunk(items, engine, options, nthread=1)
    if result.status is Status.ERROR:
        raise RuntimeError(result.message)
    g = items[0][2]
    push, closing, holding = [], [], []
    theta, cy, _ = push_to_stop([g], engine, 1, trace=push)
    closed, _, _, _ = close([g], theta, cy, engine, options, 1, trace=closing)
    centre = np.array([[g.xc, cy[0]]])
    k = int(np.argmin(result.hold.strength))
    compliant_hold([g], closed, centre, engine, options, 1, trace=holding)

    pm = push_model(g.design, g.r, g.scenario, engine)
    base = int(pm.joint("base_slide").qposadr[0])
    pj = [int(pm.joint(j).qposadr[0]) for j in JOINTS]
    push_states = np.array([[g.xc, g.y0 - q[0, base], 0.0, *q[0, pj]] for q, _ in push])
    cm = phase_model(g.design, g.r, g.scenario, engine, options, "close")
    cj = [int(cm.joint(j).qposadr[0]) for j in JOINTS]
    close_states = np.array([[g.xc, cy[0], 0.0, *q[0, cj]] for q, _ in closing])
    hm = phase_model(g.design, g.r, g.scenario, engine, options, "compliant")
    hq = [int(hm.joint(j).qposadr[0]) for j in ("object_x", "object_y", "object_turn", *JOINTS)]
    hu = [int(hm.actuator(a).id) for a in ("object_fx", "object_fy")]
    hold_states = np.array([q[k, hq] for q, _ in holding])
    hold_force = np.array([u[k, hu] for _, u in holding])
    # the hold ends for this direction when the object leaves: drop the steps after (other directions ran on)
    moving = np.flatnonzero(np.abs(np.diff(hold_states[:, 0])) + np.abs(np.diff(hold_states[:, 1])) > 0)
    end = min(len(hold_states), (int(moving[-1]) + 2) if moving.size else len(hold_states))
    return GraspTrace(result, push_states, close_states, hold_states[:end], hold_force[:end], k, engine.timestep)
