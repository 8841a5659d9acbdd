"""The engine's two scans side by side on one grid: ``compliant-grasp bench --what scan``.

Both scans run over the same cells in one process, one after the other, each
into its own empty temporary store: the single-speed scan (every trial at the
scenario's push speed, to the first success) and the multi-fidelity scan
(problem.md section 7.8). Each is read back as the report reads it
(:func:`evaluation.load_scans`) and reduced to ``(xc)max`` under the default
reading. A cell is equal when both its ``(xc)max`` and the outcome just
outside it are; a trial is compared wherever both scans hold the same xc
value, and equal when its outcome is. Substeps are the driver's count of
simulation steps, all slots together; wall times include the sweep's
bookkeeping. A scan's batch fullness is its substeps over what the batch could
have simulated in the same control steps, over the whole sweep; its rate
against raw is its substeps per second of wall time over the substeps per
second of raw ``Batch.step`` on one full batch of the engine bench's pushes
(:func:`sim.bench.raw_full_batch_rate`), measured in the same run, between the
two scans, each push as long as the single scan's mean trial.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path

from compliant_grasp.analysis.evaluation import load_scans, non_degenerate, workspace
from compliant_grasp.analysis.runs import STOP, engine_runner, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import EngineScan, FingerDesign, GraspObject, Scenario, SweepGrid
from compliant_grasp.models.scan_plan import MULTI, SINGLE
from compliant_grasp import sim
from compliant_grasp.sim.bench import raw_full_batch_rate


def _warm_up() -> None:
    """Compile (or load from numba's cache) the driver's detection before anything is timed."""
    list(sim.run_trials([(FingerDesign(25.0, 45.0, 0.1), GraspObject(0.9, 0.5), Scenario())]))


def _run(grid: SweepGrid, plan: EngineScan, folder: Path, stream) -> dict:
    stats: dict = {}
    scenario = Scenario()
    with ResultStore(folder / f"{plan.kind}.sqlite") as store:
        t0 = time.monotonic()
        summary = run_sweep(grid, engine_runner(stats=stats), store, scenario, stream=stream, plan=plan)
        wall = time.monotonic() - t0
        scans = load_scans(store, "engine", grid, cut=STOP, push_speed=scenario.push_speed, plan=plan)
    speeds = {f"{v:g}": n for v, n in scans.trials_by_speed().items()}
    return {"scans": scans, "workspace": workspace(scans), "wall_s": wall, "substeps": int(stats.get("steps", 0)),
            "batch_full": summary.batch_full, "trials_run": summary.trials_run, "certified_run": summary.certified_run, "errors": summary.errors,
            "scan_trials_by_speed": speeds}


def bench_scan(grid: SweepGrid, plan: EngineScan = EngineScan(), stream=None) -> dict:
    """Run both engine scans over the grid's cells and compare them (figures as the module docstring says)."""
    _warm_up()
    with tempfile.TemporaryDirectory(prefix="scan-bench-") as tmp:
        single = _run(grid, replace(plan, kind=SINGLE), Path(tmp), stream)
        raw = raw_full_batch_rate(single["substeps"] // max(single["trials_run"], 1))
        multi = _run(grid, replace(plan, kind=MULTI), Path(tmp), stream)
    ws_single, ws_multi = single["workspace"], multi["workspace"]
    differ = []
    for cell, a in sorted(ws_single.cells.items()):
        b = ws_multi.cells.get(cell)
        if b is None or (a.xc_max, a.outcome_beyond, a.complete) != (b.xc_max, b.outcome_beyond, b.complete):
            differ.append({"cell": list(cell), "degenerate": not non_degenerate(cell),
                           "single": [a.xc_max, a.outcome_beyond.value if a.outcome_beyond else None],
                           "multi": [b.xc_max, b.outcome_beyond.value if b and b.outcome_beyond else None]
                           if b is not None else None})
    compared = equal = 0
    for _, _, t_multi, t_single in multi["scans"].matched(single["scans"]):
        compared += 1
        equal += t_multi.trial().outcome_under(*STOP)[0] == t_single.trial().outcome_under(*STOP)[0]
    cells = len(ws_single.cells)
    return {
        "grid": {"phi_step_deg": grid.phi_step_deg, "k_ratios": list(grid.k_ratios), "radii": list(grid.radii),
                 "xc_step": grid.xc_step, "mu": grid.mu},
        "plan": replace(plan, kind=MULTI).label(),
        "cells": cells, "cells_equal": cells - len(differ),
        "non_degenerate_cells": sum(map(non_degenerate, ws_single.cells)),
        "non_degenerate_cells_equal": sum(map(non_degenerate, ws_single.cells))
        - sum(1 for d in differ if not d["degenerate"]),
        "trials_compared": compared, "trials_equal": equal,
        "substeps_single": single["substeps"], "substeps_multi": multi["substeps"],
        "substeps_ratio": multi["substeps"] / single["substeps"] if single["substeps"] else None,
        "wall_single": single["wall_s"], "wall_multi": multi["wall_s"],
        "wall_ratio": multi["wall_s"] / single["wall_s"],
        "batch_full_single": single["batch_full"], "batch_full_multi": multi["batch_full"],
        "raw_full_batch_steps_per_s": raw,
        "rate_vs_raw_single": single["substeps"] / single["wall_s"] / raw,
        "rate_vs_raw_multi": multi["substeps"] / multi["wall_s"] / raw,
        "trials_run_single": single["trials_run"], "trials_run_multi": multi["trials_run"],
        "certified_run_multi": multi["certified_run"],
        "scan_trials_by_speed_multi": multi["scan_trials_by_speed"],
        "errors_single": single["errors"], "errors_multi": multi["errors"],
        "cells_differing": differ,
    }
