"""One trial and one xc scan in the engine, with the same signatures as the analytic solver."""

from __future__ import annotations

from dataclasses import replace

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, EngineOptions, FingerDesign, FingersOption, GraspObject, Scenario, TrialResult,
    XcMax, xc_max_from, xc_scan,
)

from .driver import run_trials


def run_trial(design: FingerDesign, obj: GraspObject, scenario: Scenario, engine: EngineOptions | None = None,
              reading: ClosureReading = TWO_POINT, fingers: FingersOption = FingersOption.INDEPENDENT,
              nthread: int = 1) -> TrialResult:
    """Both fingers' pushes of one trial in the engine (backend 'engine')."""
    (result,) = [t for group in run_trials([(design, obj, scenario)], engine, nthread) for t in group]
    return replace(result, reading=ClosureReading.parse(reading), fingers=FingersOption.parse(fingers))


def xc_max(design: FingerDesign, r: float, scenario: Scenario, engine: EngineOptions | None = None,
           reading: ClosureReading = TWO_POINT, fingers: FingersOption = FingersOption.INDEPENDENT,
           step: float = 0.01, chunk: int = 8, nthread: int = 0) -> XcMax:
    """The engine's (xc)max: scan xc from outside in, ``chunk`` values per batch, to the first success."""
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    xcs = list(xc_scan(design, r, step))
    done, outcomes = [], []
    for start in range(0, len(xcs), chunk):
        part = xcs[start:start + chunk]
        results = {t.obj.xc: t for g in run_trials([(design, GraspObject(r, float(x)), scenario) for x in part],
                                                   engine, nthread) for t in g}
        for x in part:
            done.append(x)
            outcomes.append(results[float(x)].outcome_under(reading, fingers)[0])
        if any(o is not None and o.value == "success" for o in outcomes):
            break
    return xc_max_from(done, outcomes, step)
