"""The engine's grasp tests as the grasp study runs them (problem.md section 8).

A :class:`GraspRunner` maps a list of ``(spec, stop_rule)`` pairs to groups of
finished :class:`store.grasp_table.GraspRow` (each group committed at once).
Its options and version are part of every row's key.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace

from compliant_grasp import sim
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.analysis.store.result_store import trial_key
from compliant_grasp.analysis.store.versions import version_of
from compliant_grasp.models import (
    TWO_POINT, EngineOptions, Finger, FingerResult, FingersOption, GraspOptions, GraspResult, HoldVerdict,
    ParameterError, Spec, Status, TrialResult,
)

GraspSpec = tuple[Spec, str]  # ((design, object, scenario), stop rule)


@dataclass
class GraspRunner:
    """The grasp tests as the study sees them.

    name: the backend that pushed ('engine'); engine_options, grasp_options: part of every row's key.
    version: the version of the code that decides a grasp test (part of every key).
    run: maps a list of grasp specs to an iterator of lists of finished rows (keys not yet set).
    """

    name: str
    engine_options: dict | None
    grasp_options: dict | None
    version: str
    run: Callable[[list[GraspSpec]], Iterator[list[GraspRow]]]
    stop_rules: tuple[str, ...] = ("push_end",)  # the stopping points it can simulate (stored with each row)

    def trial_key(self, design, obj, scenario) -> str:
        """The key the trials table gives this push (the sweep's row of the same push, if it ran)."""
        return trial_key(self.name, design, obj, scenario, self.engine_options, version_of(self.name))


_RANK = {HoldVerdict.FORM: 0, HoldVerdict.FORCE: 1, HoldVerdict.NONE: 2}


def finger_json(f: FingerResult) -> dict:
    """A push finger's reading-free record (ending, first contact, contacts with beta [rad]) as JSON data."""
    return {"ending": f.ending.value, "first_contact": f.first_contact.value, "yc0": _finite_or_none(f.first_contact_yc),
            "travel": _finite_or_none(f.travel), "th1": _finite_or_none(f.theta1), "th2": _finite_or_none(f.theta2),
            "status": f.status.value, "contacts": [[c.site.value, c.x, c.y, c.beta_rad] for c in f.contacts]}


def _finite_or_none(v: float) -> float | None:
    return float(v) if v is not None and math.isfinite(v) else None


def grasp_row(spec: Spec, stop_rule: str, push: TrialResult, tests: Sequence[GraspResult],
              wall_s: float = 0.0) -> GraspRow:
    """One trial's row: its push, and the grasp tests of the fingers whose push touched the object.

    The trial's verdict is the best of its fingers' (form, then force, then none) and its strength the larger
    (each finger's push stops the robot where it ends, so each finger's grasp is a grasp the robot can make).
    An engine error in the push or in any test makes the row an error (no verdict).
    """
    design, obj, scenario = spec
    outcome, finger = push.outcome_under(TWO_POINT, FingersOption.INDEPENDENT)
    deciding = push.right if finger is Finger.RIGHT else push.left
    errors = [t.message for t in tests if t.status is Status.ERROR]
    status = Status.ERROR if push.status is Status.ERROR or errors else Status.OK
    message = "; ".join(m for m in (push.message, *errors) if m)
    good = [t for t in tests if t.status is Status.OK and t.hold is not None]
    verdict, strength = None, math.nan
    if good and status is Status.OK:
        verdict = min((t.hold.verdict for t in good), key=_RANK.__getitem__).value
        strength = max(t.hold.strength_min for t in good)
    record = {"push": {"right": finger_json(push.right), "left": finger_json(push.left)},
              "tests": [t.to_json() for t in tests]}
    return GraspRow(design, obj, scenario, stop_rule, outcome, finger, deciding.first_contact, bool(tests), status,
                    message, verdict, strength, wall_s, record)


def grasp_version() -> str:
    """The version keying every grasp row: the engine's grasp code version (:func:`sim.grasp_code_version`: the
    package version and a hash of ``models/``, the push's and the grasp test's sources)."""
    return sim.grasp_code_version()


SIMULATED_RULES = ("push_end",)  # the engine's grasp API stops the robot where the tested finger's push ended
PUSH_GROUP = 64  # trials whose grasps are simulated and committed together


def engine_grasp_runner(store: ResultStore, engine_options: EngineOptions | None = None,
                        grasp_options: GraspOptions | None = None, group: int = PUSH_GROUP) -> GraspRunner:
    """The engine's grasp tests (:func:`sim.grasp_trials`) after its pushes: a push the store holds (the sweep's
    row of the same trial, engine options and version) is reused; a missing one is run (``sim.run_trials``) and
    stored in the trials table too. Each group of ``group`` trials is one commit.

    The engine's grasp test stops the robot where the tested finger's push ended (``push_end``); another stored
    rule is refused with a ParameterError naming the valid one.
    """
    engine = engine_options or sim.DEFAULT_OPTIONS
    grasp = grasp_options or GraspOptions()
    opts = engine.as_dict()

    def pushes(specs: list[Spec]) -> list[TrialResult]:
        found = {}
        for spec in specs:
            hit = store.find(sim.BACKEND, *spec, opts)
            if hit is not None:
                found[spec] = hit.trial()
        missing = [s for s in specs if s not in found]
        if missing:
            ran = [t for g in sim.run_trials(missing, engine) for t in g]
            store.put(ran, opts)
            found.update({(t.design, t.obj, t.scenario): t for t in ran})
        return [replace(found[s], reading=TWO_POINT, fingers=FingersOption.INDEPENDENT) for s in specs]

    def run(items: list[GraspSpec]) -> Iterator[list[GraspRow]]:
        bad = sorted({rule for _, rule in items} - set(SIMULATED_RULES))
        if bad:
            raise ParameterError(f"stop rule {bad[0]!r} is not simulated by the engine's grasp test; valid: "
                                 f"{', '.join(SIMULATED_RULES)}")
        for start in range(0, len(items), group):
            part = items[start:start + group]
            t0 = time.monotonic()
            trials = pushes([spec for spec, _ in part])
            results = list(sim.grasp_trials(trials, engine, grasp))
            wall = time.monotonic() - t0
            by_trial: dict[tuple, list[GraspResult]] = {}
            for g in results:
                by_trial.setdefault((g.design, g.obj, g.scenario), []).append(g)
            share = wall / max(len(results), 1)
            yield [grasp_row(spec, rule, t, by_trial.get(spec, []), share * len(by_trial.get(spec, [])))
                   for (spec, rule), t in zip(part, trials)]

    return GraspRunner(sim.BACKEND, opts, grasp.as_dict(), grasp_version(), run, SIMULATED_RULES)


FRICTION_CASES = 12  # critical-friction cases rerun for a page: each is two more grasp tests


def engine_friction_holds(store: ResultStore, engine_options: EngineOptions | None = None,
                          grasp_options: GraspOptions | None = None, limit: int = FRICTION_CASES):
    """The critical-friction reruns: a function (tests, cases) -> (cases run, holds at mu_low, holds at mu_high).

    The first ``limit`` cases (in the tests' order) are rerun: the case's trial (its push from the store) gets the
    grasp test again with the rigid hold's friction at the case's mu_low and mu_high (``GraspOptions.hold_mu``,
    the same closed grasp), and the tested finger's HoldResult is kept (None on an engine error).
    """
    engine = engine_options or sim.DEFAULT_OPTIONS
    grasp = grasp_options or GraspOptions()
    opts = engine.as_dict()

    def hold_at(test: GraspResult, mu: float):
        hit = store.find(sim.BACKEND, test.design, test.obj, test.scenario, opts)
        if hit is None:
            return None
        trial = replace(hit.trial(), reading=TWO_POINT, fingers=FingersOption.INDEPENDENT)
        for g in sim.grasp_trials([trial], engine, grasp.replace(hold_mu=float(mu))):
            if g.finger is test.finger:
                return g.hold if g.status is Status.OK else None
        return None

    def holds(tests: Sequence[GraspResult], cases):
        run = list(cases)[:limit]
        return (run, [hold_at(tests[c.index], c.mu_low) for c in run],
                [hold_at(tests[c.index], c.mu_high) for c in run])

    return holds
