"""The engine backend's entry points, with the signatures of :class:`compliant_grasp.models.Backend`."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import replace

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, EngineOptions, FingerDesign, FingersOption, GraspObject, Outcome, Scenario,
    TrialResult, XcMax, xc_max_from, xc_scan,
)
from compliant_grasp.models.backend import Spec

from . import driver

SCAN_CHUNK = 8  # xc values simulated together by xc_max: a scan usually ends within the first few
# runs (specs, options) on one batch, yielding groups of finished trials: the C driver's, or another
# implementation's (sim.mjwarp)
TrialRunner = Callable[..., Iterator[list[TrialResult]]]


def run_trial(design: FingerDesign, obj: GraspObject, scenario: Scenario, reading: ClosureReading = TWO_POINT,
              fingers: FingersOption = FingersOption.INDEPENDENT, options: EngineOptions | None = None,
              *, trials: TrialRunner = driver.run_trials) -> TrialResult:
    """Both fingers' pushes of one trial in the engine, on one thread."""
    (result,) = [t for group in trials([(design, obj, scenario)], options, nthread=1) for t in group]
    return replace(result, reading=ClosureReading.parse(reading), fingers=FingersOption.parse(fingers))


def run_trials(specs: Iterable[Spec], options: EngineOptions | None = None,
               stats: dict | None = None, path_pack: driver.PathPack | None = None) -> Iterator[list[TrialResult]]:
    """Many trials on one batch on every CPU (see :func:`.driver.run_trials`), each group as it finishes;
    ``stats['steps']`` accumulates the substeps simulated when stats is given; path_pack makes each push's
    path as it ends (None: the full path)."""
    return driver.run_trials(specs, options, stats=stats, path_pack=path_pack)


def xc_max(design: FingerDesign, r: float, scenario: Scenario, reading: ClosureReading = TWO_POINT,
           fingers: FingersOption = FingersOption.INDEPENDENT, options: EngineOptions | None = None,
           step: float = 0.01, progress=None, *, trials: TrialRunner = driver.run_trials) -> XcMax:
    """The engine's (xc)max: xc scanned from outside in, SCAN_CHUNK values per batch, to the first success.

    progress: called as progress(done, total) after each batch, total being the scan's length (an upper bound:
        the scan stops at its first success). trials: the batch runner (the C driver, or MJWarp's)."""
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    xcs = list(xc_scan(design, r, step))
    done, outcomes = [], []
    for start in range(0, len(xcs), SCAN_CHUNK):
        part = xcs[start:start + SCAN_CHUNK]
        specs = [(design, GraspObject(r, float(x)), scenario) for x in part]
        results = {t.obj.xc: t for g in trials(specs, options) for t in g}
        for x in part:
            done.append(x)
            outcomes.append(results[float(x)].outcome_under(reading, fingers)[0])
        if progress is not None:
            progress(len(done), len(xcs))
        if any(o is Outcome.SUCCESS for o in outcomes):
            break
    return xc_max_from(done, outcomes, step)
