"""Engine throughput on one fixed trial set: raw Batch.step, the sweep with detection, a plain mj_step loop.

The trial set is a sweep-like sample large enough to fill the batch: every
cell of the 15-degree grid (all k ratios and radii), at BENCH_XC_PER_CELL xc
values spread evenly over the cell's geometric scan. All three figures are
measured on the same trials; (a) steps one full batch of those pushes for the
mean number of steps a push took in (b).
"""

from __future__ import annotations

import time

import numpy as np
from mujoco import batch as mjbatch

from compliant_grasp.models import EngineOptions, GraspObject, Scenario, SweepGrid, xc_scan

from .driver import MAX_SIMS, _pushes_of, run_trials
from .model import finger_model, layout

BENCH_GRID = SweepGrid(phi_step_deg=15.0)
BENCH_XC_PER_CELL = 6


def bench_specs(grid: SweepGrid = BENCH_GRID, per_cell: int = BENCH_XC_PER_CELL) -> list:
    """The bench's trials: per_cell xc values spread over every cell's scan (outermost first)."""
    specs = []
    for r in grid.radii:
        for design in grid.designs():
            xcs = list(xc_scan(design, r, grid.xc_step))
            picks = sorted({int(i) for i in np.linspace(0, len(xcs) - 1, per_cell)}) if xcs else []
            specs += [(design, GraspObject(r, float(xcs[i])), Scenario()) for i in picks]
    return specs


def bench(engine: EngineOptions | None = None, nthread: int = 0, specs=None) -> dict:
    """Simulation steps per second of (a) raw batch steps, (b) the sweep, (c) the plain loop, same trials."""
    engine = engine or EngineOptions()
    specs = specs or bench_specs()
    run_trials(specs[:1], engine, nthread)  # compile the detection kernel before timing
    stats: dict = {}
    t = time.perf_counter()
    for _ in run_trials(specs, engine, nthread, stats=stats):
        pass
    sweep_s = time.perf_counter() - t
    steps = stats["steps"]

    pushes = [p for t, spec in enumerate(specs) for p in _pushes_of(t, spec, engine)[0]]
    size = min(len(pushes), MAX_SIMS)
    models = [finger_model(p.design, p.r, p.scenario, engine) for p in pushes[:size]]
    batch = mjbatch.Batch(models[0], size, nthread)
    batch.set_models(models)
    batch.reset()
    lay = layout(models[0])
    batch.bind("mocap_pos")[:, 0, :] = np.array([[p.x, p.y0, 0.0] for p in pushes[:size]])
    speed = np.array([p.scenario.push_speed for p in pushes[:size]])
    batch.bind("qvel")[:, lay.base_q] = speed
    batch.bind("ctrl")[:, lay.base_u] = speed
    per_sim = max(1, steps // size // engine.check_every)
    t = time.perf_counter()
    for _ in range(per_sim):
        batch.step(nstep=engine.check_every)
    raw_s = time.perf_counter() - t
    raw_steps = per_sim * engine.check_every * size

    plain: dict = {}
    t = time.perf_counter()
    for _ in run_trials(specs, engine, plain=True, stats=plain):
        pass
    plain_s = time.perf_counter() - t
    raw_rate, sweep_rate, plain_rate = raw_steps / raw_s, steps / sweep_s, plain["steps"] / plain_s
    return {
        "raw_batch_steps_per_s": raw_rate,
        "sweep_steps_per_s": sweep_rate,
        "plain_loop_steps_per_s": plain_rate,
        "sweep_over_raw": sweep_rate / raw_rate,
        "sweep_over_plain": sweep_rate / plain_rate,
        "sweep_trials_per_s": len(specs) / sweep_s,
        "steps_per_push": steps / len(pushes),
        "trials": len(specs),
        "pushes": len(pushes),
        "batch_slots": size,
        "nthread": batch.nthread,
        "trial_set": {"grid_phi_step_deg": BENCH_GRID.phi_step_deg, "k_ratios": list(BENCH_GRID.k_ratios),
                      "radii": list(BENCH_GRID.radii), "xc_per_cell": BENCH_XC_PER_CELL,
                      "push_speed": Scenario().push_speed, "timestep": engine.timestep},
    }
