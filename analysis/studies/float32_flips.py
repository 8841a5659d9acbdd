"""Whether float32 explains an outcome flip between MuJoCo Warp and the C engine: the C engine rerun one ulp away.

MJWarp computes in float32: every position it holds is rounded to 24
significant bits, which at the model's length scale (the link length, 1 l)
is a step of 2^-23 l (about 1.2e-7 l; :func:`float32_step`). The experiment
reruns a flipped trial in the C engine three times: at its own xc (the
control: it must reproduce the stored C outcome) and with the object's
centre moved by that one float32 step inward and outward (xc -/+ step). The
flip is **float32-explained** when the C engine's own outcome at either
nudge equals MJWarp's outcome: a change of the start geometry as small as
float32's rounding moves the C engine across the same outcome boundary, so
the trial sits on that boundary and the two implementations fall on either
side of it by rounding. Otherwise the flip is classed ``engine_error`` when
either implementation ended the trial as an engine error (a trial error,
never an outcome, problem.md section 7), else ``unexplained``; both are
listed with the nudged C outcomes, so the reader sees what was tried.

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
NUDGES = (0, -1, 1)  # the control run, then one float32 step inward and outward [steps]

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


def nudged_specs(design, obj: GraspObject, scenario) -> list[Spec]:
    """The trial at its own xc and one float32 step either side (the order of NUDGES)."""
    step = float32_step(obj.xc)
    return [(design, GraspObject(obj.r, obj.xc + n * step), scenario) for n in NUDGES]


def classify(mjwarp_outcome: str, c_outcome: str, nudged: Sequence[str]) -> str:
    """The explanation class of a flip from the C engine's outcomes at the nudges (NUDGES[1:])."""
    if mjwarp_outcome in nudged:
        return FLOAT32
    if "error" in (mjwarp_outcome, c_outcome):
        return ENGINE_ERROR
    return UNEXPLAINED


def float32_experiment(flips: Iterable[dict], reading, fingers: FingersOption,
                       run_c: CRunner = run_c_engine) -> list[dict]:
    """Each flip with the experiment's result added; flips carry ``design``, ``obj``, ``scenario``,
    ``options`` (the C row's stored options text) and the two outcomes (keys ``mjwarp`` and ``engine``).

    Added keys: ``float32_step`` [l], ``c_rerun`` (the control run's outcome), ``c_nudged`` ({"-1": .., "+1": ..}:
    the C engine's outcome one step inward and outward), ``explanation`` (one of CLASSES) and
    ``control_reproduced`` (the control run equals the stored C outcome: the C engine is deterministic, so
    anything else is a stale store).
    """
    flips = list(flips)
    by_options: dict[str, list[int]] = {}
    for i, f in enumerate(flips):
        by_options.setdefault(f["options"], []).append(i)
    outcomes: dict[int, list[str]] = {}
    for text, idx in by_options.items():
        specs = [s for i in idx for s in nudged_specs(flips[i]["design"], flips[i]["obj"], flips[i]["scenario"])]
        results = run_c(specs, engine_options(text))
        for j, i in enumerate(idx):
            chunk = results[j * len(NUDGES):(j + 1) * len(NUDGES)]
            outcomes[i] = [_name(t.outcome_under(reading, fingers)[0]) for t in chunk]
    out = []
    for i, f in enumerate(flips):
        control, inward, outward = outcomes[i]
        extra = {"float32_step": float32_step(f["obj"].xc), "c_rerun": control,
                 "c_nudged": {"-1": inward, "+1": outward}, "control_reproduced": control == f["engine"],
                 "explanation": classify(f["mjwarp"], f["engine"], (inward, outward))}
        out.append({**f, **extra})
    return out
