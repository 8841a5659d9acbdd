"""Engine throughput on one fixed trial set: raw Batch.step, the sweep with detection, a plain mj_step loop."""

from __future__ import annotations

import time

import numpy as np
from mujoco import batch as mjbatch

from compliant_grasp.models import EngineOptions, FingerDesign, GraspObject, Scenario

from .driver import _pushes, run_trials
from .model import finger_model, layout

BENCH_DESIGNS = ((25, 45, 0.1), (10, 25, 1.0), (25, 40, 10.0), (45, 30, 1.0))
BENCH_XC = (0.1, 0.3, 0.5, 0.7)


def bench_specs(r: float = 0.9) -> list:
    """The bench's trials: the paper's named designs and one more, four xc each, r = 0.9."""
    return [(FingerDesign(*d), GraspObject(r, x), Scenario()) for d in BENCH_DESIGNS for x in BENCH_XC]


def bench(engine: EngineOptions | None = None, nthread: int = 0, specs=None) -> dict:
    """Simulation steps per second of (a) raw batch steps, (b) the sweep, (c) the plain loop, same trials."""
    engine = engine or EngineOptions()
    specs = specs or bench_specs()
    stats: dict = {}
    t = time.perf_counter()
    for _ in run_trials(specs, engine, nthread, stats=stats):
        pass
    sweep_s = time.perf_counter() - t
    steps = stats["steps"]

    pushes, _ = _pushes(specs, engine)
    models = [finger_model(p.design, p.r, p.scenario, engine) for p in pushes]
    batch = mjbatch.Batch(models[0], len(pushes), nthread)
    batch.set_models(models)
    batch.reset()
    lay = layout(models[0])
    batch.bind("mocap_pos")[:, 0, :] = np.array([[p.x, p.y0, 0.0] for p in pushes])
    speed = np.array([p.scenario.push_speed for p in pushes])
    batch.bind("qvel")[:, lay.base_q] = speed
    batch.bind("ctrl")[:, lay.base_u] = speed
    per_sim = steps // len(pushes) // engine.check_every * engine.check_every
    t = time.perf_counter()
    for _ in range(per_sim // engine.check_every):
        batch.step(nstep=engine.check_every)
    raw_s = time.perf_counter() - t
    raw_steps = per_sim * len(pushes)

    plain: dict = {}
    t = time.perf_counter()
    for _ in run_trials(specs, engine, plain=True, stats=plain):
        pass
    plain_s = time.perf_counter() - t
    return {
        "raw_batch_steps_per_s": raw_steps / raw_s,
        "sweep_steps_per_s": steps / sweep_s,
        "plain_loop_steps_per_s": plain["steps"] / plain_s,
        "sweep_trials_per_s": len(specs) / sweep_s,
        "steps_per_push": steps / len(pushes),
        "pushes": len(pushes),
        "nthread": batch.nthread,
        "trial_set": {"designs": [list(d) for d in BENCH_DESIGNS], "xc": list(BENCH_XC), "r": 0.9},
    }
