"""The engine's grasp tests as the grasp study runs them (problem.md section 8).

A :class:`GraspRunner` maps a list of ``(spec, stop_rule)`` pairs to groups of
finished :class:`store.grasp_table.GraspRow` (each group committed at once).
Its options and each stop rule's version are part of every row's key. The
engine's runner simulates two stop rules (:data:`SIMULATED_RULES`): ``push_end``
(the robot stops where the tested finger's push ended) and ``deflection_limit``
(a captured push goes on to the deflection limit, a jam or a release first;
:mod:`.grasp_pushon_rows`).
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
    TWO_POINT, Ending, EngineOptions, Finger, FingerResult, FingersOption, GraspOptions, GraspResult, HoldVerdict,
    ParameterError, Spec, Status, TrialResult,
)

from .grasp_pushon_rows import push_on_rows
from .grasp_rows import finger_json, grasp_row  # noqa: F401  (grasp_row: the rows' maker, used by the fakes too)

GraspSpec = tuple[Spec, str]  # ((design, object, scenario), stop rule)


@dataclass
class GraspRunner:
    """The grasp tests as the study sees them.

    name: the backend that pushed ('engine'); engine_options, grasp_options: part of every row's key.
    version: the version of the code that decides a grasp test (part of every key).
    run: maps a list of grasp specs to an iterator of lists of finished rows (keys not yet set).
    versions: a stop rule's own version where it differs from ``version`` (the push-on rule's covers its code).
    """

    name: str
    engine_options: dict | None
    grasp_options: dict | None
    version: str
    run: Callable[[list[GraspSpec]], Iterator[list[GraspRow]]]
    stop_rules: tuple[str, ...] = ("push_end",)  # the stopping points it can simulate (stored with each row)
    versions: dict | None = None

    def version_of(self, stop_rule: str) -> str:
        """The version keying a stop rule's rows."""
        return (self.versions or {}).get(stop_rule, self.version)

    def trial_key(self, design, obj, scenario) -> str:
        """The key the trials table gives this push (the sweep's row of the same push, if it ran)."""
        return trial_key(self.name, design, obj, scenario, self.engine_options, version_of(self.name))


def grasp_version() -> str:
    """The version keying every grasp row: the engine's grasp code version (:func:`sim.grasp_code_version`: the
    package version and a hash of ``models/``, the push's and the grasp test's sources)."""
    return sim.grasp_code_version()


def rule_versions() -> dict[str, str]:
    """Each simulated stop rule's version: ``push_end``'s is :func:`grasp_version`, the push-on rule's
    (:func:`sim.push_on_code_version`) covers its own code too, so adding it left the push_end rows' keys alone."""
    return {"push_end": grasp_version(), "deflection_limit": sim.push_on_code_version()}


# the engine's stopping rules: where the tested finger's push ended, and pushed on past a capture
SIMULATED_RULES = ("push_end", "deflection_limit")
PUSH_GROUP = 64  # trials whose grasps are simulated and committed together


def engine_grasp_runner(store: ResultStore, engine_options: EngineOptions | None = None,
                        grasp_options: GraspOptions | None = None, group: int = PUSH_GROUP) -> GraspRunner:
    """The engine's grasp tests (:func:`sim.grasp_trials`) after its pushes: a push the store holds (the sweep's
    row of the same trial, engine options and version) is reused; a missing one is run (``sim.run_trials``) and
    stored in the trials table too. Each group of ``group`` trials is one commit.

    ``push_end`` rows stop the robot where the tested finger's push ended; ``deflection_limit`` rows push a
    captured finger on first (:func:`.grasp_pushon_rows.push_on_rows`: a trial without a capture reuses its
    push_end row where stored). Another rule is refused with a ParameterError naming the valid ones.
    """
    engine = engine_options or sim.DEFAULT_OPTIONS
    grasp = grasp_options or GraspOptions()
    opts = engine.as_dict()
    versions = rule_versions()

    def pushes(specs: list[Spec]) -> list[TrialResult]:
        found = {}
        for spec in specs:
            hit = store.find(sim.BACKEND, *spec, opts)
            if hit is not None:
                found[spec] = hit.trial()
        missing = list(dict.fromkeys(s for s in specs if s not in found))  # a trial both rules ask for runs once
        if missing:
            ran = [t for g in sim.run_trials(missing, engine) for t in g]
            store.put(ran, opts)
            found.update({(t.design, t.obj, t.scenario): t for t in ran})
        return [replace(found[s], reading=TWO_POINT, fingers=FingersOption.INDEPENDENT) for s in specs]

    def push_end_rows(part: list[tuple[Spec, TrialResult]]) -> dict[Spec, GraspRow]:
        t0 = time.monotonic()
        results = list(sim.grasp_trials([t for _, t in part], engine, grasp))
        share = (time.monotonic() - t0) / max(len(results), 1)
        by_trial: dict[tuple, list[GraspResult]] = {}
        for g in results:
            by_trial.setdefault((g.design, g.obj, g.scenario), []).append(g)
        return {spec: grasp_row(spec, "push_end", t, by_trial.get(spec, []), share * len(by_trial.get(spec, [])))
                for spec, t in part}

    def run(items: list[GraspSpec]) -> Iterator[list[GraspRow]]:
        bad = sorted({rule for _, rule in items} - set(SIMULATED_RULES))
        if bad:
            raise ParameterError(f"stop rule {bad[0]!r} is not simulated by the engine's grasp test; valid: "
                                 f"{', '.join(SIMULATED_RULES)}")
        for start in range(0, len(items), group):
            part = items[start:start + group]
            trials = pushes([spec for spec, _ in part])
            done = push_end_rows([(s, t) for (s, rule), t in zip(part, trials) if rule == "push_end"])
            on = push_on_rows(store, [(s, t) for (s, rule), t in zip(part, trials) if rule == "deflection_limit"],
                              engine, grasp, versions["push_end"], done)
            yield [(done if rule == "push_end" else on)[spec] for spec, rule in part]

    return GraspRunner(sim.BACKEND, opts, grasp.as_dict(), versions["push_end"], run, SIMULATED_RULES, versions)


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
        pushed = trial.right if test.finger is Finger.RIGHT else trial.left
        at = grasp.replace(hold_mu=float(mu))
        if pushed.status is Status.OK and pushed.ending is Ending.TWO_POINT and test.push_ending is not Ending.TWO_POINT:  # a capture pushed on (its rule's test)
            tests = [g for pt in sim.push_on_grasp_trials([trial], engine, at, captured_only=True) for g in pt.tests]
        else:
            tests = sim.grasp_trials([trial], engine, at)
        for g in tests:
            if g.finger is test.finger:
                return g.hold if g.status is Status.OK else None
        return None

    def holds(tests: Sequence[GraspResult], cases):
        run = list(cases)[:limit]
        return (run, [hold_at(tests[c.index], c.mu_low) for c in run],
                [hold_at(tests[c.index], c.mu_high) for c in run])

    return holds
