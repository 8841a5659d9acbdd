"""Whether float32 explains an outcome flip between MuJoCo Warp and the C engine: the C engine rerun one step away.

MJWarp computes in float32: every position it holds is rounded to 24
significant bits, which at the model's length scale (the link length, 1 l)
is a step of 2^-23 l (about 1.2e-7 l; :func:`float32_step`). The experiment
reruns a flipped trial in the C engine five times: at its own start state
(the control: it must reproduce the stored C outcome), then with one
contact-relevant quantity moved by that one float32 step, each way: the
object's centre xc (``xc-1``, ``xc+1``: the contact geometry) and the
object's start height (``y0-1``, ``y0+1``, through the engine's
``start_gap``: when each contact is first seen, the quantity a substep's
rounding moves). The flip is **float32-explained** when the C engine's own
outcome at any nudge equals MJWarp's outcome: a change of the start state
as small as float32's rounding moves the C engine across the same outcome
boundary, so the trial sits on that boundary and the two implementations
fall on either side of it by rounding. Otherwise the flip is classed
``engine_error`` when either implementation ended the trial as an engine
error (a trial error, never an outcome, problem.md section 7), else
``unexplained``; both are listed with the nudged C outcomes, so the reader
sees what was tried.

Outcomes are read under the comparison's reading and fingers; an engine
error reads as ``error``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from compliant_grasp import sim
from compliant_grasp.models import EngineOptions, FingersOption, GraspObject, TrialResult
from compliant_grasp.models.backend import Spec

FLOAT32 = "float32"
ENGINE_ERROR = "engine_error"
UNEXPLAINED = "unexplained"
CLASSES = (FLOAT32, ENGINE_ERROR, UNEXPLAINED)
# the control run, then one float32 step of xc and of the start height, each way: (name, quantity, steps)
NUDGES = (("control", "xc", 0), ("xc-1", "xc", -1), ("xc+1", "xc", 1), ("y0-1", "y0", -1), ("y0+1", "y0", 1))

# runs specs in the C engine under engine options; returns one result per spec, in order
CRunner = Callable[[Sequence[Spec], EngineOptions], list[TrialResult]]


def float32_step(xc: float) -> float:
    """One float32 ulp at the scale of the object's position: at max(1 l, |xc|) (2^-23 l below 2 l)."""
    return float(np.spacing(np.float32(max(1.0, abs(xc)))))


def engine_options(text: str) -> EngineOptions:
    """The engine options of a stored row (canonical JSON, :func:`analysis.store.options_text`)."""
    if not text:
        return EngineOptions()
    return EngineOptions(**{k: tuple(v) if isinstance(v, list) else v for k, v in json.loads(text).items()})


def run_c_engine(specs: Sequence[Spec], options: EngineOptions) -> list[TrialResult]:
    """The specs on one C-engine batch, results in the specs' order."""
    done = {}
    for group in sim.run_trials(list(specs), options):
        for t in group:
            done[(t.design, t.obj, t.scenario)] = t
    return [done[(d, o, s)] for d, o, s in specs]


def _name(outcome) -> str:
    return "error" if outcome is None else outcome.value


def nudged_runs(design, obj: GraspObject, scenario, options: EngineOptions) -> list[tuple[Spec, EngineOptions]]:
    """The trial's runs in the order of NUDGES: (spec, engine options); the start height moves with start_gap."""
    runs = []
    for _, quantity, n in NUDGES:
        if quantity == "xc":
            runs.append(((design, GraspObject(obj.r, obj.xc + n * float32_step(obj.xc)), scenario), options))
        else:
            runs.append(((design, obj, scenario), options.replace(start_gap=options.start_gap + n * float32_step(1.0))))
    return runs


def classify(mjwarp_outcome: str, c_outcome: str, nudged: Sequence[str]) -> str:
    """The explanation class of a flip from the C engine's outcomes at the nudges (NUDGES[1:])."""
    if mjwarp_outcome in nudged:
        return FLOAT32
    if "error" in (mjwarp_outcome, c_outcome):
        return ENGINE_ERROR
    return UNEXPLAINED


def _run_all(runs: list[tuple[Spec, EngineOptions]], run_c: CRunner) -> list[TrialResult]:
    """Every run, grouped by engine options (one C batch per group), results in the runs' order."""
    groups: dict[EngineOptions, list[int]] = {}
    for i, (_, options) in enumerate(runs):
        groups.setdefault(options, []).append(i)
    out: list[TrialResult | None] = [None] * len(runs)
    for options, idx in groups.items():
        for i, t in zip(idx, run_c([runs[i][0] for i in idx], options)):
            out[i] = t
    return out


def float32_experiment(flips: Iterable[dict], reading, fingers: FingersOption,
                       run_c: CRunner = run_c_engine) -> list[dict]:
    """Each flip with the experiment's result added; flips carry ``design``, ``obj``, ``scenario``,
    ``options`` (the C row's stored options text) and the two outcomes (keys ``mjwarp`` and ``engine``).

    Added keys: ``float32_step`` [l], ``c_rerun`` (the control run's outcome), ``c_nudged`` (nudge name of
    NUDGES -> the C engine's outcome there), ``explanation`` (one of CLASSES) and ``control_reproduced`` (the
    control run equals the stored C outcome: the C engine is deterministic, so anything else is a stale store).
    """
    flips = list(flips)
    runs = [r for f in flips for r in nudged_runs(f["design"], f["obj"], f["scenario"], engine_options(f["options"]))]
    results = _run_all(runs, run_c)
    out = []
    for j, f in enumerate(flips):
        chunk = results[j * len(NUDGES):(j + 1) * len(NUDGES)]
        names = [_name(t.outcome_under(reading, fingers)[0]) for t in chunk]
        nudged = dict(zip((n for n, _, _ in NUDGES[1:]), names[1:]))
        extra = {"float32_step": float32_step(f["obj"].xc), "c_rerun": names[0], "c_nudged": nudged,
                 "control_reproduced": names[0] == f["engine"],
                 "explanation": classify(f["mjwarp"], f["engine"], names[1:])}
        out.append({**f, **extra})
    return out
