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


def _passed_outside(t1, t2, tip, beta1, beta2, a1, a2):
    """:func:`.detect._passed_outside` on arrays (or scalars): the object has passed the finger on the outside."""
    with np.errstate(invalid="ignore"):
        side1 = t1 & (np.cos(beta1 - a1) < detect.OUTER_COS)
        side2 = t2 & ~tip & (np.cos(beta2 - a2) < detect.OUTER_COS)
        at_tip = t2 & tip & ((beta2 < -0.5 * math.pi) | (beta2 < a2 - math.pi))
    return side1 | side2 | at_tip


class _Run:
    """The per-push memory of a push on (the driver's per-slot memory, as numpy rows) and its endings."""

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
    c = dict(phi1=np.array([d.phi1 for d in design]), phi2=np.array([d.phi2 for d in design]),
             k2=np.array([d.k2 for d in design]), r=np.array([t.obj.r for t, _, _, _ in pushes]),
             x=np.array([p[2] for p in pushes]), y0=np.array([p[3] for p in pushes]),
             travel_limit=np.array([s.travel_limit for s in scen]),
             t_limit=np.array([_time_limit(d, s, engine) for d, s in zip(design, scen)]))
    speed = np.array([s.push_speed for s in scen])
    path_every = np.maximum(1, np.round(PATH_TRAVEL / (speed * engine.timestep * engine.check_every))).astype(int)
    bt.mocap[:, 0, :] = np.stack([c["x"], c["y0"], np.zeros(n)], axis=1)
    bt.qvel[:, lay.base_q] = speed
    bt.ctrl[:, lay.base_u] = speed
    bt.b.forward(bt.ids)
    run = _Run(n)
    active = np.ones(n, dtype=bool)
    age = 0
    cf, cv, cval = np.empty((5, n), dtype=np.bool_), np.empty((2, n, 2)), np.empty((9, n))
    while active.any():
        bt.step(active, engine.check_every)
        age += 1
        ids = np.flatnonzero(active).astype(np.int64)
        cy = c["y0"] - bt.qpos[:, lay.base_q]
        detect.classify_rows(ids, bt.sensordata, bt.qpos, lay.link1, lay.link2, lay.j1_q, lay.j2_q, c["phi1"],
                             c["phi2"], c["x"], cy, c["r"], c["k2"], detect.TIP_TOL, cf, cv, cval)
        k = ids.size
        _step(ids, bt, lay, run, cf[:, :k], cv[:, :k], cval[:, :k], cy[ids], c, age % path_every[ids] == 0, engine)
        active &= (run.why < 0) & np.array([not e for e in bt.error])
    return [_result(i, trial, finger, run, bt, engine) for i, (trial, finger, _, _) in enumerate(pushes)]


def _step(ids, bt, lay, run: _Run, flags, vec, val, cy, c, path_point, engine: EngineOptions) -> None:
    """One control step of the pushes ids: the driver's endings (detect.decide) without the two-point contact."""
    t1, t2, tip, pr1, pr2 = flags
    beta1, beta2, pen, a1, a2 = val[0], val[1], val[6], val[7], val[8]
    sd, q, qv = bt.sensordata[ids], bt.qpos[ids], bt.qvel[ids]
    y = q[:, lay.base_q]
    on_face = sd[:, lay.face] > 0
    touch = t1 | t2
    lever = np.hypot(vec[0, :, 0], vec[0, :, 1])
    first = ~run.started[ids] & (pr1 | pr2)
    run.y_first[ids] = np.where(first, y, run.y_first[ids])
    run.lever_ref[ids] = np.where(first & pr1 & ~t2, lever, run.lever_ref[ids])
    run.started[ids] |= first
    run.last_touch[ids] = np.where(touch, y, run.last_touch[ids])
    run.pressed[0, ids] |= pr1
    run.pressed[1, ids] |= pr2
    started = run.started[ids]
    travel = y - run.y_first[ids]
    caught = started & t1 & t2 & run.pressed[:, ids].all(axis=0) & np.isnan(run.capture[ids])
    run.capture[ids] = np.where(caught, travel, run.capture[ids])  # the driver's push ended here; this one goes on
    why = np.full(ids.size, -1, dtype=np.int64)  # the later rule overrides the earlier, as in detect.decide
    for hit, code in ((~started & (on_face | (cy - c["r"][ids] <= 0)), EngineEnding.FACE_FIRST),
                      (started & ~touch & (y - run.last_touch[ids] > RELEASE_TRAVEL), EngineEnding.LOST),
                      (started & (np.abs(sd[:, lay.drive_force]) >= (1 - 1e-9) * engine.jam_force),
                       EngineEnding.DRIVE_JAM),
                      (started & on_face, EngineEnding.FACE),
                      (started & (a1 <= engine.limit_tol), EngineEnding.A1_LIMIT),
                      (started & _passed_outside(t1, t2, tip, beta1, beta2, a1, a2), EngineEnding.PASSED)):
        why[hit] = int(code)
    fast = (np.abs(qv[:, lay.j1_q]) > engine.max_joint_speed) | (np.abs(qv[:, lay.j2_q]) > engine.max_joint_speed)
    errors = ((bt.time[ids] > c["t_limit"][ids], detect.TIME_LIMIT),
              (started & (travel > c["travel_limit"][ids]), detect.TRAVEL_LIMIT),
              (fast, detect.JOINT_SPEED), (pen > engine.penetration_tol, detect.PENETRATION))
    error = np.full(ids.size, -1, dtype=np.int64)
    for hit, code in errors:
        error[hit] = code
    lever_before = run.lever_ref[ids].copy()
    run.lever_ref[ids] = np.where(started & path_point & t1 & ~t2, lever, run.lever_ref[ids])
    for j in np.flatnonzero(error >= 0):
        bt.fail(int(ids[j]), detect.ERRORS[error[j]].format(pen=engine.penetration_tol, speed=engine.max_joint_speed))
    for j in np.flatnonzero((error < 0) & (why >= 0)):
        i = int(ids[j])
        run.why[i] = why[j]
        run.final[i] = (travel[j], q[j, lay.j1_q], q[j, lay.j2_q], bool(t1[j]), vec[0, j].copy(), beta1[j],
                        bool(t2[j]), bool(tip[j]), vec[1, j].copy(), beta2[j], cy[j], lever_before[j])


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
