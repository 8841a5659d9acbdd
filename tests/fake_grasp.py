"""A deterministic stand-in for the engine's grasp tests, for the grasp study's store, scan and report tests
(never shipped).

The push is :func:`fake_backend.fake_trial`'s. Where it touches a finger
(anything but released or no contact) the grasp is tested: form-closed for
xc below ``edge - 0.15``, force-closed below ``edge``, else neither; the
strength falls linearly from 4 at xc = 0 to 0 at ``edge + 0.1``. Pushing on to
the deflection limit (``stop_rule='deflection_limit'``) moves every threshold
out by 0.05. ``fail_after`` raises after that many groups (a killed run).
"""

from __future__ import annotations

import math

from compliant_grasp.analysis.runs.grasp_runner import GraspRunner
from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.models import Ending, Status

from fake_backend import fake_trial


class Killed(RuntimeError):
    """The fake's stand-in for a kill in the middle of a study."""


def fake_grasp_row(spec, stop_rule: str) -> GraspRow:
    design, obj, scenario = spec
    t = fake_trial(design, obj, scenario, backend="engine")
    outcome, finger = t.outcome_under(t.reading)
    f = t.right if finger.value == "right" else t.left
    touched = any(x.ending not in (Ending.RELEASED, Ending.NO_CONTACT) for x in (t.right, t.left))
    edge = 0.2 + 0.002 * design.phi2_deg + (0.02 if design.k_ratio < 1 else 0.0)
    edge += 0.05 if stop_rule == "deflection_limit" else 0.0
    if not touched:
        return GraspRow(design, obj, scenario, stop_rule, outcome, finger, f.first_contact, False, Status.OK)
    verdict = "form" if obj.xc < edge - 0.15 else "force" if obj.xc < edge else "none"
    strength = max(0.0, 4.0 * (1.0 - obj.xc / (edge + 0.1)))
    record = {"directions_deg": [30.0 * i for i in range(12)],
              "displacement": [0.001 if verdict != "none" else 0.5] * 12, "strength_by_direction": [strength] * 12}
    return GraspRow(design, obj, scenario, stop_rule, outcome, finger, f.first_contact, True, Status.OK,
                    verdict=verdict, strength=strength, wall_s=0.01, record=record)


def fake_grasp_runner(grasp_options=None, fail_after: int | None = None, version: str = "fake+0") -> GraspRunner:
    calls = {"groups": 0}

    def run(specs):
        for spec, rule in specs:
            if fail_after is not None and calls["groups"] >= fail_after:
                raise Killed(f"killed after {fail_after} groups")
            calls["groups"] += 1
            yield [fake_grasp_row(spec, rule)]

    return GraspRunner("engine", {"fake": True}, grasp_options or {"grip": 1.0}, version, run)


def nan_free(x: float) -> float:
    return -1.0 if math.isnan(x) else x
