"""The push-on rule's grasp test in the engine (problem.md section 8.1): push on past a capture, then grasp.

Under the stopping rule ``deflection_limit`` the robot does not stop at a
two-point contact: a finger push that captured goes on until the finger's
deflection limit, a jam or a release, and the grasp test (close, both rigid
holds, compliant hold: :mod:`.grasp`, unchanged) starts there.

- :func:`push_on` runs pushes that captured again from their start on the
  driver's own single-finger model (the left finger as the right one at -xc),
  stepping ``check_every`` substeps at a time as the driver does and
  classifying every control step with the driver's compiled contact reading
  (:func:`.detect.classify_rows`), with every ending of :func:`.detect.decide`
  except the two-point contact. Up to the capture its path is the driver's;
  the capture is noted (its travel) and the push goes on.
- :func:`push_on_grasp_trials` tests each captured finger where its push on
  ended (a push on that releases the object gets no test, as a released push
  never does), and, unless ``captured_only``, every other touching finger as
  :func:`.grasp.grasp_trials` does (its test is the push_end test: the robot
  stops where that finger's push ended).

This file is outside :data:`.grasp.GRASP_SOURCES`, so the push_end tests'
version does not change with it; :func:`push_on_code_version` keys the push-on
rows and covers it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from compliant_grasp.models import (
    GRASPED_ENDINGS, ContactPoint, ContactSite, EngineOptions, Ending, Finger, FingerResult, GraspOptions,
    GraspResult, Status, TrialResult, pressed_into_face, source_version,
)
from compliant_grasp.models.approach import first_contact
from compliant_grasp.models.mjcf import start_height

from . import detect
from .driver import PATH_TRAVEL
from .endings import RELEASE_TRAVEL, EngineEnding, ending_message
from .grasp import CHUNK, GRASP_SOURCES, _grasps_of, _run_chunk
from .grasp_phases import Grasp, _Batch
from .model import finger_model, layout

PUSH_ON_SOURCES = GRASP_SOURCES + (Path(__file__).resolve(),)


def push_on_code_version() -> str:
    """The version keying every push-on grasp row: the grasp test's sources and this file."""
    return source_version(PUSH_ON_SOURCES)


@dataclass(frozen=True)
class PushedOn:
    """One captured finger push, pushed on: the push's end as a FingerResult, and the capture's travel [l]
    (NaN where the push on did not pass a two-point contact)."""

    result: FingerResult
    capture_travel: float


def _time_limit(design, scenario, engine: EngineOptions) -> float:
    return 2.0 * (engine.start_gap + scenario.travel_limit) / scenario.push_speed


class _Run:
    """The per-push state of a push on (the driver's per-slot memory, as numpy rows)."""

    def __init__(self, n: int):
        self.y_first = np.full(n, np.nan)
        self.last_touch = np.zeros(n)
        self.lever_ref = np.full(n, np.nan)
        self.pressed = np.zeros((2, n), dtype=bool)
        self.started = np.zeros(n, dtype=bool)
        self.capture = np.full(n, np.nan)
        self.why = np.full(n, -1, dtype=np.int64)
        self.final: list = [None] * n


def push_on(fingers: Sequence[tuple[TrialResult, Finger]], engine: EngineOptions, nthread: int = 0) -> list[PushedOn]:
    """Push each (trial, finger) again from its start with the capture ignored, to the deflection limit, a jam or a
    release; an engine error (as the driver's: penetration, joint speed, travel or time limit, a MuJoCo warning
    or a non-finite state) is a FingerResult with Status.ERROR."""
    if not fingers:
        return []
    pushes = []
    for trial, finger in fingers:
        x = trial.obj.xc if finger is Finger.RIGHT else -trial.obj.xc
        yc, _ = first_contact(trial.design, trial.obj.r, x)
        pushes.append((trial, finger, x, yc + engine.start_gap))
    bt = _Batch([finger_model(t.design, t.obj.r, t.scenario, engine) for t, _, _, _ in pushes], nthread)
    lay = layout(bt.model)
    n = bt.n
    design = [t.design for t, _, _, _ in pushes]
    scen = [t.scenario for t, _, _, _ in pushes]
    phi1, phi2 = np.array([d.phi1 for d in design]), np.array([d.phi2 for d in design])
    k2, r = np.array([d.k2 for d in design]), np.array([t.obj.r for t, _, _, _ in pushes])
    x, y0 = np.array([p[2] for p in pushes]), np.array([p[3] for p in pushes])
    speed = np.array([s.push_speed for s in scen])
    travel_limit = np.array([s.travel_limit for s in scen])
    t_limit = np.array([_time_limit(d, s, engine) for d, s in zip(design, scen)])
    path_every = np.maximum(1, np.round(PATH_TRAVEL / (speed * engine.timestep * engine.check_every))).astype(int)
    bt.mocap[:, 0, :] = np.stack([x, y0, np.zeros(n)], axis=1)
    bt.qvel[:, lay.base_q] = speed
    bt.ctrl[:, lay.base_u] = speed
    bt.b.forward(bt.ids)
    run = _Run(n)
    active = np.ones(n, dtype=bool)
    age = 0
    ids_all = np.arange(n, dtype=np.int64)
    cf, cv, cval = np.empty((5, n), dtype=np.bool_), np.empty((2, n, 2)), np.empty((9, n))
    while active.any():
        bt.step(active, engine.check_every)
        age += 1
        cy = y0 - bt.qpos[:, lay.base_q]
        detect.classify_rows(ids_all, bt.sensordata, bt.qpos, lay.link1, lay.link2, lay.j1_q, lay.j2_q, phi1, phi2,
                             x, cy, r, k2, detect.TIP_TOL, cf, cv, cval)
        for i in np.flatnonzero(active):
            _decide(i, bt, lay, run, cf[:, i], cv[:, i], cval[:, i], cy[i], y0[i], r[i], age % path_every[i] == 0,
                    engine, travel_limit[i], t_limit[i])
            if run.why[i] >= 0 or bt.error[i]:
                active[i] = False
    return [_result(i, trial, finger, run, bt, engine) for i, (trial, finger, _, _) in enumerate(pushes)]


def _decide(i, bt, lay, run: _Run, flags, vec, val, cy, y0, r, path_point, engine: EngineOptions, travel_limit,
            t_limit) -> None:
    """One control step of push i: the driver's endings (detect.decide) without the two-point contact."""
    t1, t2, tip, pr1, pr2 = (bool(v) for v in flags)
    beta1, beta2, pen, a1, a2 = val[0], val[1], val[6], val[7], val[8]
    sd, q, qv = bt.sensordata[i], bt.qpos[i], bt.qvel[i]
    y = q[lay.base_q]
    on_face = sd[lay.face] > 0
    if not run.started[i] and (pr1 or pr2):
        run.y_first[i] = y
        if pr1 and not t2:
            run.lever_ref[i] = math.hypot(vec[0, 0], vec[0, 1])
        run.started[i] = True
    if t1 or t2:
        run.last_touch[i] = y
    run.pressed[0, i] |= pr1
    run.pressed[1, i] |= pr2
    started = run.started[i]
    travel = y - run.y_first[i]
    if started and t1 and t2 and run.pressed[:, i].all() and math.isnan(run.capture[i]):
        run.capture[i] = travel  # the capture: the driver's push ended here; this one goes on
    why = -1
    if not started and (on_face or cy - r <= 0):
        why = EngineEnding.FACE_FIRST
    if started and not (t1 or t2) and y - run.last_touch[i] > RELEASE_TRAVEL:
        why = EngineEnding.LOST
    if started and abs(sd[lay.drive_force]) >= (1 - 1e-9) * engine.jam_force:
        why = EngineEnding.DRIVE_JAM
    if started and on_face:
        why = EngineEnding.FACE
    if started and a1 <= engine.limit_tol:
        why = EngineEnding.A1_LIMIT
    if started and detect._passed_outside(t1, t2, tip, beta1, beta2, a1, a2):
        why = EngineEnding.PASSED
    error = ""
    if bt.time[i] > t_limit:
        error = detect.ERRORS[detect.TIME_LIMIT]
    if started and travel > travel_limit:
        error = detect.ERRORS[detect.TRAVEL_LIMIT]
    if abs(qv[lay.j1_q]) > engine.max_joint_speed or abs(qv[lay.j2_q]) > engine.max_joint_speed:
        error = detect.ERRORS[detect.JOINT_SPEED].format(speed=engine.max_joint_speed)
    if pen > engine.penetration_tol:
        error = detect.ERRORS[detect.PENETRATION].format(pen=engine.penetration_tol)
    lever_before = run.lever_ref[i]
    if started and path_point and t1 and not t2:
        run.lever_ref[i] = math.hypot(vec[0, 0], vec[0, 1])
    if error:
        bt.fail(i, error)
    elif why >= 0:
        run.why[i] = why
        run.final[i] = (travel, q[lay.j1_q], q[lay.j2_q], t1, vec[0].copy(), beta1, t2, tip, vec[1].copy(), beta2,
                        cy, lever_before)


def _result(i, trial: TrialResult, finger: Finger, run: _Run, bt, engine: EngineOptions) -> PushedOn:
    """Push i's end as a FingerResult (the first contact as the captured push's)."""
    before = trial.right if finger is Finger.RIGHT else trial.left
    sign = 1.0 if finger is Finger.RIGHT else -1.0
    fc_yc = float(before.first_contact_yc)
    if bt.error[i] or run.final[i] is None:
        return PushedOn(FingerResult(finger, Ending.NO_CONTACT, before.first_contact, fc_yc, 0.0, 0.0, 0.0, (),
                                     status=Status.ERROR, message=f"push on: {bt.error[i] or 'did not end'}"),
                        float(run.capture[i]))
    travel, th1, th2, t1, p1, beta1, t2, tip, p2, beta2, cy, lever_before = run.final[i]
    why = EngineEnding(int(run.why[i]))
    if why is EngineEnding.DRIVE_JAM and pressed_into_face(bool(t1 and not t2), math.hypot(*p1), float(lever_before),
                                                           float(cy - trial.obj.r)):
        why = EngineEnding.PRESSED_AT_BASE
    ending, message = ending_message(why, engine, trial.design)
    contacts = []
    if t1:
        contacts.append(ContactPoint(ContactSite.LINK1, float(sign * p1[0]), float(p1[1]), float(beta1)))
    if t2:
        contacts.append(ContactPoint(ContactSite.TIP if tip else ContactSite.LINK2, float(sign * p2[0]),
                                     float(p2[1]), float(beta2)))
    capture = float(run.capture[i])
    note = (f"pushed on past the capture at travel {capture:.4f} l" if math.isfinite(capture)
            else "pushed on: no two-point contact on the way")
    return PushedOn(FingerResult(finger, ending, before.first_contact, fc_yc, float(travel), float(th1), float(th2),
                                 tuple(contacts), message=f"{message} ({note})"), capture)


def captured(f: FingerResult) -> bool:
    """Whether a finger's push ended at a capture (the pushes the push-on rule pushes on)."""
    return f.status is Status.OK and f.ending is Ending.TWO_POINT


@dataclass(frozen=True)
class PushOnTrial:
    """One trial under the push-on rule: its push with the captured fingers pushed on (``trial``), those
    fingers' pushes on (``pushed``, by finger), and the grasp tests (right finger first)."""

    trial: TrialResult
    pushed: dict
    tests: list


def push_on_grasp_trials(trials: Iterable[TrialResult], engine: EngineOptions | None = None,
                         options: GraspOptions | None = None, nthread: int = 0, chunk: int = CHUNK,
                         captured_only: bool = False) -> Iterator[PushOnTrial]:
    """The push-on rule's grasp tests after finished engine trials' pushes, one PushOnTrial per trial in order.

    A captured finger (its push ended two-point) is pushed on (:func:`push_on`) and tested where the push on
    ended, if it ended touching the object (deflection limit or jam); its test's ``capture`` is the capture's
    contacts (what the closure readings judge), its ``push_ending`` how the push on ended. Every other finger in
    GRASPED_ENDINGS gets the push_end test, unless captured_only. chunk: trials' captured pushes run together.
    """
    engine = engine or EngineOptions()
    options = options or GraspOptions()
    pending: list[TrialResult] = []
    for trial in trials:
        pending.append(trial)
        if sum(captured(f) for t in pending for f in (t.right, t.left)) >= chunk:
            yield from _push_on_group(pending, engine, options, nthread, chunk, captured_only)
            pending = []
    if pending:
        yield from _push_on_group(pending, engine, options, nthread, chunk, captured_only)


def _push_on_group(trials, engine, options, nthread, chunk, captured_only) -> list[PushOnTrial]:
    for t in trials:
        _grasps_of(t, engine)  # refuses link1_policy=actuate with one line, before anything runs
    wanted = [(t, f.finger) for t in trials for f in (t.right, t.left) if captured(f)]
    pushed = dict(zip(((id(t), f) for t, f in wanted), push_on(wanted, engine, nthread)))
    items, on_trials = [], []
    for t in trials:
        plain = dict(_grasps_of(t, engine))  # (refuses link1_policy=actuate with one line)
        mine = {f: p for (k, f), p in pushed.items() if k == id(t)}
        on = replace(t, **{("right" if f is Finger.RIGHT else "left"): p.result for f, p in mine.items()})
        on_trials.append((on, mine))
        y0 = start_height(t.design, t.obj, engine)
        for f in (on.right, on.left):
            if f.finger in mine:
                if f.status is Status.OK and f.ending in GRASPED_ENDINGS:
                    items.append((on, f.finger, Grasp(t.design, t.obj.r, t.obj.xc, t.scenario, y0, float(f.end_yc))))
            elif not captured_only and f.finger in plain:
                items.append((on, f.finger, plain[f.finger]))
    results: list[GraspResult] = []
    for start in range(0, len(items), chunk):
        results += _run_chunk(items[start:start + chunk], engine, options, nthread)
    out, k = [], 0
    for (on, mine), t in zip(on_trials, trials):
        tests = []
        while k < len(items) and items[k][0] is on:
            g = results[k]
            if g.finger in mine:  # the readings judge the contacts at the capture the push went on past
                before = t.right if g.finger is Finger.RIGHT else t.left
                g = replace(g, capture=before.contacts)
            tests.append(g)
            k += 1
        out.append(PushOnTrial(on, mine, tests))
    return out


__all__ = ["PushOnTrial", "PushedOn", "captured", "push_on", "push_on_code_version", "push_on_grasp_trials"]
