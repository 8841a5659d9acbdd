"""The push-on rule's grasp rows (stop rule ``deflection_limit``, problem.md section 8.1).

Only a finger push that captured needs new simulation: it is pushed on past its
two-point contact to the deflection limit, a jam or a release, and tested
there (:func:`sim.push_on_grasp_trials`). Every other finger's test under the
push-on rule is its push_end test, so a trial whose push_end row is stored
takes those tests from it (``record['reused']`` names the fingers), and a
trial with no capture is its push_end row under the new rule; where no
push_end row is stored, the same tests are simulated.
"""

from __future__ import annotations

import time
from dataclasses import replace

from compliant_grasp import sim
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspRow, GraspTable, grasp_key
from compliant_grasp.models import EngineOptions, Finger, GraspOptions, Spec, TrialResult
from compliant_grasp.sim.grasp_pushon import PushOnTrial, captured

from .grasp_rows import finger_json, grasp_row

PUSH_ON_RULE = "deflection_limit"


def _extra(pt: PushOnTrial, before: TrialResult, reused: list[str]) -> dict:
    """The push-on record fields: the fingers pushed on, their pushes as captured and the capture's travel [l]."""
    mine = sorted(pt.pushed, key=lambda f: f is Finger.LEFT)
    by = {Finger.RIGHT: before.right, Finger.LEFT: before.left}
    return {"pushed_on": [f.value for f in mine], "capture": {f.value: finger_json(by[f]) for f in mine},
            "capture_travel": {f.value: pt.pushed[f].capture_travel for f in mine}, "reused": reused}


def push_on_rows(store: ResultStore, part: list[tuple[Spec, TrialResult]], engine: EngineOptions,
                 grasp: GraspOptions, push_end_version: str, fresh: dict | None = None) -> dict[Spec, GraspRow]:
    """The push-on rows of (spec, push) pairs (keys not yet set), by spec.

    push_end_version: the version of the push_end rows that may be reused (found by their key);
    fresh: push_end rows just made and not yet stored, by spec (reused first).
    """
    table = GraspTable(store)
    opts, gopts = engine.as_dict(), grasp.as_dict()
    rows: dict[Spec, GraspRow] = {}
    partial, full = [], []  # trials with a capture and a stored push_end row; those to simulate whole
    for spec, trial in part:
        end = (fresh or {}).get(spec) or table.find(grasp_key(*spec, "push_end", opts, gopts, push_end_version))
        caps = [f.finger for f in (trial.right, trial.left) if captured(f)]
        if end is not None and not caps:
            tested = [t["finger"] for t in end.record.get("tests", ())]
            rows[spec] = replace(end, stop_rule=PUSH_ON_RULE, key="", version="", trial_key="", wall_s=0.0,
                                 record={**end.record, "pushed_on": [], "capture": {}, "capture_travel": {},
                                         "reused": tested})
        elif end is not None:
            partial.append((spec, trial, [t for t in end.record.get("tests", ()) if Finger(t["finger"]) not in caps]))
        else:
            full.append((spec, trial, []))
    for group, only in ((partial, True), (full, False)):
        if not group:
            continue
        t0 = time.monotonic()
        done = list(sim.push_on_grasp_trials([t for _, t, _ in group], engine, grasp, captured_only=only))
        share = (time.monotonic() - t0) / max(sum(len(pt.tests) for pt in done), 1)
        for (spec, trial, reused), pt in zip(group, done):
            rows[spec] = grasp_row(spec, PUSH_ON_RULE, pt.trial, pt.tests, share * len(pt.tests), reused,
                                   _extra(pt, trial, [t["finger"] for t in reused]))
    return rows
