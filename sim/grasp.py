"""The grasp test in the engine (problem.md section 8): from a push's end, close both fingers and test the hold.

Public: :func:`grasp_trials` (the pushes of finished engine trials, in chunks
of one batch per phase) and :func:`grasp_trial` (one trial: the push, then its
grasps). A grasp is tested after every push that ended ``two_point``,
``deflection_limit`` or ``jammed`` (:data:`models.GRASPED_ENDINGS`): the robot
re-runs the push with both fingers to where that push ended, closes them,
and holds the freed object rigidly (mu = 0 and the scenario's mu) and
compliantly. Results are deterministic and independent of the chunking.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from compliant_grasp.models import (
    FACE, GRASPED_ENDINGS, ClosedContact, ClosedFinger, ClosedGrasp, EngineOptions, Finger, FingerDesign,
    FingersOption, GraspObject, GraspOptions, GraspResult, HoldResult, Link1Policy, ParameterError, Scenario, Status,
    TrialResult, TWO_POINT, verdict_of,
)
from compliant_grasp.models import source_version
from compliant_grasp.models.mjcf import start_height

from . import driver
from .detect import TIP_TOL
from .grasp_phases import FINGERS, SENSORS, Grasp, at_range, close, compliant_hold, push_to_stop, rigid_hold
from .model import RESULT_SOURCES

CHUNK = 32  # grasps per batch of each phase (the holds run 3 x directions simulations per grasp)
_HERE = Path(__file__).resolve().parent
# the files that decide a grasp result, beside the push's (models/ is part of every source version)
GRASP_SOURCES = RESULT_SOURCES + (_HERE / "grasp.py", _HERE / "grasp_phases.py")


def grasp_code_version() -> str:
    """The version to store with every grasp result: the package version and a hash of GRASP_SOURCES."""
    return source_version(GRASP_SOURCES)


def _grasps_of(trial: TrialResult, engine: EngineOptions) -> list[tuple[Finger, Grasp]]:
    """The grasps to test after a trial's pushes: one per finger whose push ended touching the object."""
    if trial.scenario.link1_policy is not Link1Policy.PUSH:
        raise ParameterError(f"link1_policy={trial.scenario.link1_policy.value!r} is not valid for a grasp test; "
                             "valid: push (the re-run of the push to the stop follows problem.md section 2.2)")
    design, obj, scenario = trial.design, trial.obj, trial.scenario
    y0 = start_height(design, obj, engine)
    out = []
    for f in (trial.right, trial.left):
        if f.status is Status.OK and f.ending in GRASPED_ENDINGS:
            out.append((f.finger, Grasp(design, obj.r, obj.xc, scenario, y0, float(f.end_yc))))
    return out


def _contacts(row: np.ndarray, adr: dict, centre: np.ndarray, r: float, theta: np.ndarray,
              design: FingerDesign) -> tuple[ClosedContact, ...]:
    """The closed contacts from one simulation's contact sensors (found, force(3), dist, pos(3), normal(3), ...)."""
    out = []
    for name in SENSORS:
        a = adr[name]
        if row[a] <= 0:
            continue
        n = row[a + 8:a + 10] / max(np.hypot(row[a + 8], row[a + 9]), 1e-300)  # from the finger geom to the object
        point = centre - r * n
        if name == "face_contact":
            finger, site = None, FACE
        else:
            finger = Finger(name.split("_")[0])
            site = name.split("_")[1]
            if site == "link2":
                t1, t2 = (theta[0:2] if finger is Finger.RIGHT else theta[2:4])
                a1, a2 = design.phi1 + t1, design.phi1 + design.phi2 + t1 + t2
                px = point[0] if finger is Finger.RIGHT else -point[0]
                along = (px - math.cos(a1)) * math.cos(a2) + (point[1] - math.sin(a1)) * math.sin(a2)
                site = "tip" if along > 1.0 - TIP_TOL else "link2"
        out.append(ClosedContact(finger, site, (float(point[0]), float(point[1])), (float(n[0]), float(n[1])),
                                 float(row[a + 1]) / design.k2))
    return tuple(out)


def _run_chunk(items, engine: EngineOptions, options: GraspOptions, nthread: int) -> list[GraspResult]:
    grasps = [g for _, _, g in items]
    theta, cy, err_push = push_to_stop(grasps, engine, nthread)
    closed, sensed, adr, err_close = close(grasps, theta, cy, engine, options, nthread)
    centres = np.stack([[g.xc for g in grasps], cy], axis=1)
    # each contact's distance at the close (found contacts only): the rigid hold removes its preload
    dists = np.stack([np.where(sensed[:, adr[s]] > 0, sensed[:, adr[s] + 4], 0.0) for s in SENSORS], axis=1)
    d_form, err_form = rigid_hold(grasps, closed, dists, centres, engine, options, frictionless=True, nthread=nthread)
    d_force, err_force = rigid_hold(grasps, closed, dists, centres, engine, options, frictionless=False,
                                    nthread=nthread)
    strength, err_comp = compliant_hold(grasps, closed, centres, engine, options, nthread)
    results = []
    for i, (trial, finger, g) in enumerate(items):
        pushed = trial.right if finger is Finger.RIGHT else trial.left
        base = dict(design=g.design, obj=trial.obj, scenario=g.scenario, finger=finger, push_ending=pushed.ending,
                    capture=pushed.contacts, options=options)
        errors = [(phase, e) for phase, e in (("push to the stop", err_push[i]), ("close", err_close[i]),
                                              ("rigid hold, mu = 0", err_form[i]),
                                              ("rigid hold, mu", err_force[i]), ("compliant hold", err_comp[i])) if e]
        if errors:
            results.append(GraspResult(**base, closed=None, hold=None, status=Status.ERROR,
                                       message="; ".join(f"{p}: {e}" for p, e in errors)))
            continue
        contacts = _contacts(sensed[i], adr, centres[i], g.r, closed[i], g.design)
        ranged = at_range(g.design, closed[i], engine.limit_tol)
        fingers = tuple(ClosedFinger(f, float(closed[i, 2 * k]), float(closed[i, 2 * k + 1]),
                                     any(c.finger is f and c.force > 0 for c in contacts), ranged[k])
                        for k, f in enumerate(FINGERS))
        reached = bool(cy[i] <= g.stop_yc + 1e-9)
        state = ClosedGrasp((float(centres[i, 0]), float(centres[i, 1])), g.r, contacts, pushed.ending,
                            float(pushed.first_contact_yc - cy[i]), fingers, reached)
        held_form = tuple(bool(d < options.hold_distance) for d in d_form[i])
        held_force = tuple(bool(d < options.hold_distance) for d in d_force[i])
        hold = HoldResult(tuple(float(a) for a in options.angles), tuple(float(d) for d in d_form[i]),
                          tuple(float(d) for d in d_force[i]), held_form, held_force,
                          verdict_of(held_form, held_force), tuple(float(s) for s in strength[i]),
                          float(np.min(strength[i])))
        results.append(GraspResult(**base, closed=state, hold=hold))
    return results


def grasp_trials(trials: Iterable[TrialResult], engine: EngineOptions | None = None,
                 options: GraspOptions | None = None, nthread: int = 0, chunk: int = CHUNK) -> Iterator[GraspResult]:
    """The grasp tests after finished engine trials' pushes, in the trials' order (right finger first).

    trials: TrialResults of the engine (``sim.run_trials``, or a store's) under link1_policy=push.
    Yields one GraspResult per push that ended in GRASPED_ENDINGS; a trial with none yields nothing.
    chunk: grasps simulated together per phase.
    """
    engine = engine or EngineOptions()
    options = options or GraspOptions()
    pending = []
    for trial in trials:
        pending.extend((trial, finger, g) for finger, g in _grasps_of(trial, engine))
        while len(pending) >= chunk:
            yield from _run_chunk(pending[:chunk], engine, options, nthread)
            pending = pending[chunk:]
    if pending:
        yield from _run_chunk(pending, engine, options, nthread)


def grasp_trial(design: FingerDesign, obj: GraspObject, scenario: Scenario, engine: EngineOptions | None = None,
                options: GraspOptions | None = None, nthread: int = 0) -> tuple[TrialResult, list[GraspResult]]:
    """One trial's push in the engine, then a grasp test after each of its pushes that ended touching the object."""
    engine = engine or EngineOptions()
    (trial,) = [t for group in driver.run_trials([(design, obj, scenario)], engine, nthread=1) for t in group]
    trial = TrialResult(trial.backend, trial.design, trial.obj, trial.scenario, trial.right, trial.left, TWO_POINT,
                        FingersOption.INDEPENDENT)
    return trial, list(grasp_trials([trial], engine, options, nthread))
