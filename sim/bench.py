"""Engine throughput on one fixed trial set: raw Batch.step, the sweep with detection, a plain mj_step loop.

The trial set is a sweep-like sample: every cell of the 15-degree grid (all
k ratios and radii), at BENCH_XC_PER_CELL xc values spread evenly over the
cell's geometric scan (its outermost, middle and innermost value). (a) and (b)
are measured on the whole set; (c), the slow plain loop, on a fixed sample of
it (:func:`plain_sample`). (a) replays the simulation steps of (b) with no
detection: the same pushes in the same slot pool, each stepped (by ids) for
exactly the substeps it took in (b), so (a) and (b) simulate the same states
and their ratio is the cost of detection and bookkeeping. A second raw figure
steps one full batch of all those pushes together (ids None) for the mean
push length: the engine's throughput on that mix, states the sweep never
simulates included (pushes carry on past their endings).
"""

from __future__ import annotations

import os
import time

import numpy as np

from compliant_grasp.models import EngineOptions, GraspObject, ParameterError, Scenario, SweepGrid, xc_scan

from .driver import MAX_SIMS, REFILL_SHARE, _pushes_of, _Slots, run_trials
from .model import finger_model

BENCH_GRID = SweepGrid(phi_step_deg=15.0)
BENCH_XC_PER_CELL = 3
RAW_XC_PER_CELL = 6  # raw_full_batch_rate's trial set: 1572 pushes, the batch as full as the grid fills it
# (c), the plain mj_step loop, runs on PLAIN_SAMPLE trials of the set that push, spread evenly over it: a rate,
# and the whole set's loop would take most of the bench's time for the same figure
PLAIN_SAMPLE = 12


def plain_sample(specs: list, engine: EngineOptions, size: int = PLAIN_SAMPLE) -> list:
    """The plain loop's trials: size trials of specs that push (geometry proves contact for at least one
    finger), at evenly spaced positions of those trials in set order (the first and the last included); the
    same trials on every run."""
    pushing = [spec for t, spec in enumerate(specs) if _pushes_of(t, spec, engine)[0]]
    if len(pushing) <= size:
        return pushing
    return [pushing[int(i)] for i in np.linspace(0, len(pushing) - 1, size).round()]


def bench_specs(grid: SweepGrid = BENCH_GRID, per_cell: int = BENCH_XC_PER_CELL) -> list:
    """The bench's trials: per_cell xc values spread over every cell's scan (outermost first)."""
    specs = []
    for r in grid.radii:
        for design in grid.designs():
            xcs = list(xc_scan(design, r, grid.xc_step))
            picks = sorted({int(i) for i in np.linspace(0, len(xcs) - 1, per_cell)}) if xcs else []
            specs += [(design, GraspObject(r, float(xcs[i])), Scenario()) for i in picks]
    return specs


def replay_steps(pushes: list, steps: list[int], engine: EngineOptions, nthread: int,
                 max_sims: int = MAX_SIMS) -> tuple[int, float]:
    """Step each push for its given substeps in the driver's slot pool, no detection; (substeps, seconds).

    Pushes start exactly as in the sweep (the pool's own load, refilled by the
    driver's rule); only the Batch.step calls are timed.
    """
    size = min(len(pushes), max_sims)
    slots = _Slots(size, finger_model(pushes[0].design, pushes[0].r, pushes[0].scenario, engine), engine, nthread)
    left = np.zeros(size, dtype=np.int64)  # substeps each slot still has to run
    queue = list(zip(pushes, steps))[::-1]
    total, seconds = 0, 0.0
    while True:
        free = np.flatnonzero(left <= 0)
        if free.size and queue and free.size >= min(len(queue), size // REFILL_SHARE, size - free.size + 1):
            take = [queue.pop() for _ in range(min(free.size, len(queue)))]
            slots.load(free[:len(take)], [p for p, _ in take])
            left[free[:len(take)]] = [n for _, n in take]
        ids = np.flatnonzero(left > 0)
        if ids.size == 0:
            return total, seconds
        t = time.perf_counter()
        slots.batch.step(ids.astype(np.int32), nstep=engine.check_every)
        seconds += time.perf_counter() - t
        left[ids] -= engine.check_every
        total += ids.size * engine.check_every


def full_batch_steps(pushes: list, per_sim: int, engine: EngineOptions, nthread: int) -> tuple[int, float]:
    """Step the first MAX_SIMS pushes together (ids None) for per_sim substeps each; (substeps, seconds)."""
    size = min(len(pushes), MAX_SIMS)
    slots = _Slots(size, finger_model(pushes[0].design, pushes[0].r, pushes[0].scenario, engine), engine, nthread)
    slots.load(np.arange(size), pushes[:size])
    calls = max(1, per_sim // engine.check_every)
    t = time.perf_counter()
    for _ in range(calls):
        slots.batch.step(nstep=engine.check_every)
    return calls * engine.check_every * size, time.perf_counter() - t


def raw_full_batch_substeps(per_sim: int, engine: EngineOptions | None = None) -> int:
    """The substeps :func:`raw_full_batch_rate` simulates for pushes of per_sim substeps (its cost)."""
    engine = engine or EngineOptions()
    specs = bench_specs(per_cell=RAW_XC_PER_CELL)
    pushes = sum(len(_pushes_of(t, spec, engine)[0]) for t, spec in enumerate(specs))
    return min(pushes, MAX_SIMS) * max(1, per_sim // engine.check_every) * engine.check_every


def raw_full_batch_rate(per_sim: int, engine: EngineOptions | None = None, nthread: int = 0, specs=None) -> float:
    """Substeps per second of raw Batch.step on one full batch of the bench's pushes (:func:`full_batch_steps`,
    per_sim substeps each): the engine's own throughput, for a sweep's rate to be set against."""
    engine = engine or EngineOptions()
    specs = specs or bench_specs(per_cell=RAW_XC_PER_CELL)
    pushes = [p for t, spec in enumerate(specs) for p in _pushes_of(t, spec, engine)[0]]
    steps, seconds = full_batch_steps(pushes, max(per_sim, engine.check_every), engine, nthread)
    return steps / seconds


def bench(engine: EngineOptions | None = None, nthread: int = 0, specs=None, repeats: int = 3) -> dict:
    """Simulation steps per second of (a) raw batch steps, (b) the sweep, (c) the plain loop, same trials.

    (b) and (a) are measured repeats times, alternately, and the rates are their
    medians; the ratio (b)/(a) is the median of the repeats' own ratios, each
    pairing a (b) with the (a) measured right after it, so that a change of the
    machine's load between repeats cancels (on a shared machine one run can be
    off by a fifth). The slow plain loop (c) runs once, on :func:`plain_sample`'s trials.
    """
    if not (isinstance(repeats, int) and repeats >= 1):
        raise ParameterError(f"repeats={repeats!r} is out of range; valid: an integer >= 1")
    t_bench = time.perf_counter()
    engine = engine or EngineOptions()
    specs = specs or bench_specs()
    run_trials(specs[:1], engine, nthread)  # compile the detection kernel before timing
    pushes = [p for t, spec in enumerate(specs) for p in _pushes_of(t, spec, engine)[0]]
    sweep_rates, raw_rates, replayed_equal = [], [], True
    for _ in range(repeats):
        stats: dict = {"push_steps": {}}
        t = time.perf_counter()
        for _ in run_trials(specs, engine, nthread, stats=stats):
            pass
        sweep_s = time.perf_counter() - t
        steps = stats["steps"]
        raw_steps, raw_s = replay_steps(pushes, [stats["push_steps"][p.trial, p.finger] for p in pushes], engine,
                                        nthread)
        sweep_rates.append(steps / sweep_s)
        raw_rates.append(raw_steps / raw_s)
        replayed_equal &= raw_steps == steps
    full_steps, full_s = full_batch_steps(pushes, steps // len(pushes), engine, nthread)

    plain: dict = {}
    sample = plain_sample(specs, engine)
    t = time.perf_counter()
    for _ in run_trials(sample, engine, plain=True, stats=plain):
        pass
    plain_s = time.perf_counter() - t
    raw_rate, sweep_rate, plain_rate = float(np.median(raw_rates)), float(np.median(sweep_rates)), plain["steps"] / plain_s
    ratios = [b / a for a, b in zip(raw_rates, sweep_rates)]
    return {
        "raw_batch_steps_per_s": raw_rate,
        "sweep_steps_per_s": sweep_rate,
        "plain_loop_steps_per_s": plain_rate,
        "sweep_over_raw": float(np.median(ratios)),
        "sweep_over_plain": sweep_rate / plain_rate,
        "repeats": repeats,
        "sweep_over_raw_per_repeat": ratios,
        "raw_batch_steps_per_s_per_repeat": raw_rates,
        "sweep_steps_per_s_per_repeat": sweep_rates,
        "raw_full_batch_steps_per_s": full_steps / full_s,
        "sweep_over_raw_full_batch": sweep_rate / (full_steps / full_s),
        "replayed_steps_equal_sweep_steps": replayed_equal,
        "sweep_trials_per_s": len(specs) * sweep_rate / steps,
        "steps_per_push": steps / len(pushes),
        "trials": len(specs),
        "plain_loop_trials": len(sample),
        "plain_loop_sample": f"{len(sample)} of the set's trials that push, evenly spaced in set order",
        "plain_loop_steps": plain["steps"],
        "bench_seconds": time.perf_counter() - t_bench,
        "pushes": len(pushes),
        "batch_slots": min(len(pushes), MAX_SIMS),
        "nthread": nthread or os.cpu_count(),  # Batch's 0: all CPUs
        "trial_set": {"grid_phi_step_deg": BENCH_GRID.phi_step_deg, "k_ratios": list(BENCH_GRID.k_ratios),
                      "radii": list(BENCH_GRID.radii), "xc_per_cell": BENCH_XC_PER_CELL,
                      "push_speed": Scenario().push_speed, "timestep": engine.timestep},
    }
