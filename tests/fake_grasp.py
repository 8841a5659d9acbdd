"""A deterministic stand-in for the engine's grasp tests, for the grasp study's store, scan and report tests
(never shipped).

The push is :func:`fake_backend.fake_trial`'s. Where it touches a finger
(anything but released or no contact) the grasp is tested: form-closed for
xc below ``edge - 0.15``, force-closed below ``edge``, else neither; the
strength falls linearly from 4 at xc = 0 to 0 at ``edge + 0.1``; the left finger's
test (after its deflection limit) has its edge 0.1 further out. ``fail_after`` raises after that many groups
(a killed run).
"""

from __future__ import annotations

from compliant_grasp.analysis.runs.grasp_runner import GraspRunner, grasp_row
from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.models import (
    GRASPED_ENDINGS, ClosedContact, ClosedFinger, ClosedGrasp, Finger, GraspOptions, GraspResult, HoldResult,
    HoldVerdict,
)

from fake_backend import fake_trial


class Killed(RuntimeError):
    """The fake's stand-in for a kill in the middle of a study."""


def _fake_test(design, obj, scenario, f) -> GraspResult:
    """The fake grasp test of one touching finger: form below edge - 0.15, force below edge, else none."""
    edge = 0.2 + 0.002 * design.phi2_deg + (0.02 if design.k_ratio < 1 else 0.0)
    if f.finger is Finger.LEFT:
        edge += 0.1  # the left finger's test (after its deflection limit) holds further out
    verdict = HoldVerdict.FORM if obj.xc < edge - 0.15 else HoldVerdict.FORCE if obj.xc < edge else HoldVerdict.NONE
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
    return GraspResult(design, obj, scenario, f.finger, f.ending, f.contacts, closed, hold, options)


def fake_grasp_row(spec, stop_rule: str) -> GraspRow:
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

    return GraspRunner("engine", {"fake": True}, grasp_options or {"grip": 1.0}, version, run)

