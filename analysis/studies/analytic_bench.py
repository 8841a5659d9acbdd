"""``compliant-grasp bench --what analytic``: the analytic sweep's throughput against the kernel's own, one run.

The same trials, every xc of every cell of the grid (the sweep's whole scans)
under the paper's scenario, are solved three times in one process, each on
``workers`` fork processes in chunks of the sweep's size (:func:`runs.analytic_runner`):

1. the kernel alone: each worker solves its chunk and returns how many it solved
   (no paths packed, nothing sent back, nothing stored);
2. the sweep (:func:`runs.run_sweep`) into an empty temporary store: workers pack
   each trial's paths for the store, the main process keeps the books and writes
   the rows;
3. the kernel alone again.

The sweep's rate is set against the mean of the two kernel passes around it,
so that a drift of the machine's load during the run cancels to first order;
so is its CPU time (main process and workers) against the kernel passes'
workers' CPU time, a figure the machine's load changes less.
The sweep's main process's CPU time over its wall time says how busy the main
process was (1.0: a whole core, the workers waiting on it), its workers' CPU
time what they spent; both are read from the operating system's counts.
"""

from __future__ import annotations

import os
import resource
import tempfile
import time
from pathlib import Path

from compliant_grasp.analysis import solver
from compliant_grasp.analysis.runs import analytic_runner, run_sweep
from compliant_grasp.analysis.runs.pool import Unfinished, guarded_map
from compliant_grasp.analysis.runs.sweep import cells
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import FingerDesign, GraspObject, JamRule, Scenario, SweepGrid, xc_scan

CHUNK = 128  # trials per worker task, as the sweep's analytic runner sends them
CHUNK_TIMEOUT_S = 30.0


def _solve_count(specs) -> list[int]:
    """A worker's chunk solved by the kernel alone: [how many trials it solved]."""
    return [sum(len(group) for group in solver.run_trials(specs))]


def sweep_specs(grid: SweepGrid, scenario: Scenario) -> list:
    """Every xc of every cell of the grid, in the sweep's order (the trials a whole-scan sweep solves)."""
    return [(d, GraspObject(r, float(x)), scenario) for d, r in cells(grid) for x in xc_scan(d, r, grid.xc_step)]


def kernel_pass(specs: list, workers: int) -> tuple[int, float, float]:
    """The kernel alone over specs on workers processes; (trials solved, wall seconds, workers' CPU seconds)."""
    chunks = [specs[i:i + CHUNK] for i in range(0, len(specs), CHUNK)]
    kids0, t0 = _children_cpu(), time.perf_counter()
    solved = sum(r[0] for r in guarded_map(_solve_count, chunks, workers, CHUNK_TIMEOUT_S,
                                           lambda spec: Unfinished(spec, "timed out"))
                 if not isinstance(r[0], Unfinished))
    return solved, time.perf_counter() - t0, _children_cpu() - kids0


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def sweep_pass(grid: SweepGrid, scenario: Scenario, workers: int, folder: Path) -> dict:
    """The analytic sweep over the grid into an empty store; its figures (trials, wall and CPU seconds)."""
    with ResultStore(folder / "analytic.sqlite") as store:
        cpu0, kids0, t0 = time.process_time(), _children_cpu(), time.perf_counter()
        summary = run_sweep(grid, analytic_runner(workers), store, scenario, stream=open(os.devnull, "w"))
        wall = time.perf_counter() - t0
        return {"trials": summary.trials_run, "errors": summary.errors, "wall_s": wall,
                "main_cpu_s": time.process_time() - cpu0, "workers_cpu_s": _children_cpu() - kids0,
                "stored": store.count()}


def _warm_up() -> None:
    """Compile (or load from numba's cache) the kernel here, so that the forked workers inherit it."""
    for rule in JamRule:
        solver.run_trial(FingerDesign(25.0, 45.0, 0.1), GraspObject(0.9, 0.3), Scenario(jam_rule=rule))


def bench_analytic(grid: SweepGrid, workers: int | None = None) -> dict:
    """Kernel, sweep, kernel over the grid's trials (see the module docstring); a JSON-ready dict."""
    workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    _warm_up()
    load_s = time.perf_counter() - t0
    scenario = Scenario(mu=grid.mu)
    specs = sweep_specs(grid, scenario)
    before = kernel_pass(specs, workers)
    with tempfile.TemporaryDirectory(prefix="analytic-bench-") as tmp:
        sweep = sweep_pass(grid, scenario, workers, Path(tmp))
    after = kernel_pass(specs, workers)
    kernel_rates = [n / s for n, s, _ in (before, after)]
    kernel_cpu = (before[2] + after[2]) / 2
    kernel_rate = sum(kernel_rates) / 2
    sweep_rate = sweep["trials"] / sweep["wall_s"]
    return {
        "what": "analytic",
        "grid": {"phi_step_deg": grid.phi_step_deg, "k_ratios": list(grid.k_ratios), "radii": list(grid.radii),
                 "xc_step": grid.xc_step, "mu": grid.mu},
        "trials": len(specs),
        "workers": workers,
        "kernel_trials_per_s": kernel_rate,
        "kernel_trials_per_s_before_after": kernel_rates,
        "sweep_trials_per_s": sweep_rate,
        "sweep_over_kernel": sweep_rate / kernel_rate,
        "kernel_seconds_before_after": [before[1], after[1]],
        "sweep_seconds": sweep["wall_s"],
        "sweep_trials_run": sweep["trials"],
        "sweep_errors": sweep["errors"],
        "sweep_rows_stored": sweep["stored"],
        "sweep_main_cpu_s": sweep["main_cpu_s"],
        "sweep_main_cpu_over_wall": sweep["main_cpu_s"] / sweep["wall_s"],
        "sweep_workers_cpu_s": sweep["workers_cpu_s"],
        "kernel_workers_cpu_s_before_after": [before[2], after[2]],
        "sweep_cpu_over_kernel_cpu": (sweep["workers_cpu_s"] + sweep["main_cpu_s"]) / kernel_cpu,
        "kernel_load_seconds": load_s,
    }
