"""Quasi-staticity, shown: a fixed set of trials rerun while halving the push speed and the time step.

Each level halves the speed of the one before, from a speed too fast to be
quasi-static down; then, at the push speed in use (the default, which the
sub-grid certificate of :mod:`analysis.speed_certificate` picks at or below
this study's choice), the time step likewise. A level
is converged when the next halving changes no outcome and moves th1, th2 at
the end of every push by less than ``ANGLE_TOL_DEG``; the chosen setting is the
coarsest level from which every finer level of its sequence is converged too.
"""

from __future__ import annotations

import math
from pathlib import Path
from dataclasses import dataclass

from compliant_grasp.models import TWO_POINT, EngineOptions, ParameterError, FingerDesign, GraspObject, Scenario

from compliant_grasp.models import source_version

from .driver import run_trials
from .model import RESULT_SOURCES

ANGLE_TOL_DEG = 0.5
CONVERGENCE_TRIALS = ((25, 45, 0.1, 0.9, 0.4), (10, 25, 0.1, 0.9, 0.4), (25, 40, 0.1, 0.9, 0.4),
                      (25, 45, 0.1, 0.5, 0.3), (45, 30, 1.0, 0.5, 0.2), (25, 45, 10.0, 0.9, 0.2))


@dataclass(frozen=True)
class Level:
    """One setting's results: per trial (outcome, th1 [deg], th2 [deg]) of the deciding finger."""

    name: str
    push_speed: float
    timestep: float
    rows: tuple


def _run(speed: float, engine: EngineOptions, name: str) -> Level:
    specs = [(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario(push_speed=speed))
             for p1, p2, k, r, xc in CONVERGENCE_TRIALS]
    results = {(t.design, t.obj): t for g in run_trials(specs, engine) for t in g}
    rows = []
    for d, o, _ in specs:
        t = results[(d, o)]
        f = t.deciding
        outcome = t.outcome.value if t.outcome is not None else f"error: {t.message}"
        rows.append((outcome, math.degrees(f.theta1), math.degrees(f.theta2)))
    return Level(name, speed, engine.timestep, tuple(rows))


COARSEST_SPEED = 0.8  # [l/s]: the speed sequence starts here (not quasi-static on this set)
COARSEST_TIMESTEP = 0.005  # [s]: the time-step sequence starts here (twice the solref time constant's limit)


def _verdicts(seq: list[Level]) -> list[dict]:
    out = []
    for a, b in zip(seq, seq[1:]):
        same = all(x[0] == y[0] for x, y in zip(a.rows, b.rows))
        dmax = max(max(abs(x[1] - y[1]), abs(x[2] - y[2])) for x, y in zip(a.rows, b.rows))
        out.append({"from": a.name, "to": b.name, "outcomes_equal": same, "max_angle_change_deg": dmax,
                    "converged": same and dmax < ANGLE_TOL_DEG})
    return out


def coarsest(levels: list, converged: list[bool]):
    """The coarsest of levels (coarse to fine) from which every further halving is converged (the finest if none is).

    converged[i]: whether halving levels[i] (to levels[i + 1]) is converged.
    """
    chosen = levels[-1]
    for level, ok in zip(reversed(levels[:-1]), reversed(converged)):
        if not ok:
            break
        chosen = level
    return chosen


def study(engine: EngineOptions | None = None, speed: float = COARSEST_SPEED, timestep: float = COARSEST_TIMESTEP,
          levels: int = 5) -> dict:
    """Halve the push speed from speed (levels levels), choose; then halve the time step from timestep at the
    default push speed (the one every sweep uses)."""
    if not (isinstance(levels, int) and levels >= 2):
        raise ParameterError(f"levels={levels!r} is out of range; valid: an integer >= 2")
    engine = engine or EngineOptions()
    speeds = [_run(speed / 2 ** i, engine, f"v={speed / 2 ** i:g}") for i in range(levels)]
    speed_verdicts = _verdicts(speeds)
    chosen_speed = coarsest(speeds, [v["converged"] for v in speed_verdicts]).push_speed
    in_use = Scenario().push_speed
    steps = [_run(in_use, engine.replace(timestep=timestep / 2 ** i), f"dt={timestep / 2 ** i:g}")
             for i in range(levels - 1)]
    step_verdicts = _verdicts(steps)
    chosen_step = coarsest(steps, [v["converged"] for v in step_verdicts]).timestep
    seqs = {"push_speed": speeds, "timestep": steps}
    return {"trials": [list(t) for t in CONVERGENCE_TRIALS], "reading": TWO_POINT.name,
            "levels": {k: [{"name": l.name, "push_speed": l.push_speed, "timestep": l.timestep,
                            "rows": [list(r) for r in l.rows]} for l in seq] for k, seq in seqs.items()},
            "verdict": {"push_speed": speed_verdicts, "timestep": step_verdicts},
            "chosen": {"push_speed": chosen_speed, "timestep": chosen_step, "timestep_at_push_speed": in_use},
            "defaults": {"push_speed": Scenario().push_speed, "timestep": engine.timestep}}


def code_version() -> str:
    """The version of a cached study: the engine's result-deciding source and this module's own."""
    return source_version((*RESULT_SOURCES, Path(__file__).resolve()))
