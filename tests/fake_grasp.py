"""A deterministic stand-in for the engine's grasp tests, for the grasp study's store, scan and report tests
(never shipped).

The push is :func:`fake_backend.fake_trial`'s. Where it touches a finger
(anything but released or no contact) the grasp is tested: form-closed for
xc below ``edge - 0.15``, force-closed below ``edge``, else neither; the
strength falls linearly from 4 at xc = 0 to 0 at ``edge + 0.1``; the left finger's
test (after its deflection limit) has its edge 0.1 further out. ``fail_after`` raises after that many groups
(a killed run). Under the push-on rule (stop rule ``deflection_limit``) a
captured right finger is pushed on: to the deflection limit for xc below
``edge - 0.05`` (its grasp form-closed below ``edge - 0.1``), else it releases the
object (no test); every other finger's test is the push_end test.
"""

from __future__ import annotations

from dataclasses import replace

from compliant_grasp.analysis.runs.grasp_runner import GraspRunner, finger_json, grasp_row
from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.models import (
    GRASPED_ENDINGS, ClosedContact, Ending, ClosedFinger, ClosedGrasp, Finger, GraspOptions, GraspResult, HoldResult,
    HoldVerdict,
)

from fake_backend import fake_trial


class Killed(RuntimeError):
    """The fake's stand-in for a kill in the middle of a study."""


def _edge(design) -> float:
    return 0.2 + 0.002 * design.phi2_deg + (0.02 if design.k_ratio < 1 else 0.0)


def _fake_test(design, obj, scenario, f, capture=None) -> GraspResult:
    """The fake grasp test of one touching finger: form below edge - 0.15, force below edge, else none; a capture
    pushed on (capture: its contacts at the capture) is form-closed below edge - 0.1."""
    edge = _edge(design)
    if f.finger is Finger.LEFT:
        edge += 0.1  # the left finger's test (after its deflection limit) holds further out
    form_edge = edge - (0.1 if capture is not None else 0.15)
    verdict = HoldVerdict.FORM if obj.xc < form_edge else HoldVerdict.FORCE if obj.xc < edge else HoldVerdict.NONE
    strength = max(0.0, 4.0 * (1.0 - obj.xc / (edge + 0.1)))
    options = GraspOptions(directions=12)
    n = options.directions
    held = verdict is not HoldVerdict.NONE
    hold = HoldResult(tuple(options.angles), (0.001 if verdict is HoldVerdict.FORM else 0.5,) * n,
                      (0.001 if held else 0.5,) * n, (verdict is HoldVerdict.FORM,) * n, (held,) * n, verdict,
                      (strength,) * n, strength)
    contacts = tuple(ClosedContact(side, "tip", (x, 0.5), (-x / abs(x), 0.0), 1.0)
                     for side, x in ((Finger.RIGHT, 0.6), (Finger.LEFT, -0.6)))
    closed = ClosedGrasp((0.0, 0.5), obj.r, contacts, f.ending, f.travel,
                         (ClosedFinger(Finger.RIGHT, 0.1, 0.2, True, False), ClosedFinger(Finger.LEFT, 0.1, 0.2, True, False)))
    return GraspResult(design, obj, scenario, f.finger, f.ending, f.contacts if capture is None else capture, closed,
                       hold, options)


def fake_push_on_row(spec) -> GraspRow:
    """The fake's row under the push-on rule."""
    design, obj, scenario = spec
    push = fake_trial(design, obj, scenario, backend="engine")
    before = push.right
    extra = {"pushed_on": [], "capture": {}, "capture_travel": {}, "reused": []}
    if before.ending is Ending.TWO_POINT:
        on = (replace(before, ending=Ending.DEFLECTION_LIMIT, travel=before.travel + 0.2)
              if obj.xc < _edge(design) - 0.05 else replace(before, ending=Ending.RELEASED, contacts=()))
        push = replace(push, right=on)
        extra = {"pushed_on": ["right"], "capture": {"right": finger_json(before)},
                 "capture_travel": {"right": before.travel}, "reused": []}
    tests = [_fake_test(design, obj, scenario, f, before.contacts if f is push.right and extra["pushed_on"] else None)
             for f in (push.right, push.left) if f.ending in GRASPED_ENDINGS]
    return grasp_row(spec, "deflection_limit", push, tests, wall_s=0.01 * len(tests), extra=extra)


def fake_grasp_row(spec, stop_rule: str) -> GraspRow:
    if stop_rule == "deflection_limit":
        return fake_push_on_row(spec)
    design, obj, scenario = spec
    push = fake_trial(design, obj, scenario, backend="engine")
    tests = [_fake_test(design, obj, scenario, f) for f in (push.right, push.left)
             if f.ending in GRASPED_ENDINGS]
    return grasp_row(spec, stop_rule, push, tests, wall_s=0.01 * len(tests))


def fake_grasp_runner(grasp_options=None, fail_after: int | None = None, version: str = "fake+0") -> GraspRunner:
    calls = {"groups": 0}

    def run(specs):
        for spec, rule in specs:
            if fail_after is not None and calls["groups"] >= fail_after:
                raise Killed(f"killed after {fail_after} groups")
            calls["groups"] += 1
            yield [fake_grasp_row(spec, rule)]

    return GraspRunner("engine", {"fake": True}, grasp_options or {"grip": 1.0}, version, run,
                       ("push_end", "deflection_limit"))

