"""The engine's push speed, certified on a sub-grid: every cell's (xc)max at a speed and at half of it.

The convergence study (:mod:`sim.convergence`) picks the speed on six fixed
trials; this checks the pick where it matters, on whole xc scans: a speed is
certified on a grid when halving it moves no cell's (xc)max (default reading)
by more than one xc step. Each speed's trials go to a store of their own, so
the main store never mixes speeds.
"""

from __future__ import annotations

from pathlib import Path

from compliant_grasp.models import EngineOptions, Scenario, SweepGrid

from .store import ResultStore
from .sweep import engine_runner, run_sweep
from .workspace import load_scans, workspace


def certify_speeds(grid: SweepGrid, speeds: list[float], folder, engine: EngineOptions | None = None,
                   stream=None) -> dict:
    """Sweep the grid at each speed (engine, push policy) and compare each speed's (xc)max with the next one's."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    values, runs = {}, []
    for v in speeds:
        with ResultStore(folder / f"speed_{v:g}.sqlite") as store:
            summary = run_sweep(grid, engine_runner(engine), store, scenario=Scenario(push_speed=v), stream=stream)
            ws = workspace(load_scans(store, "engine", grid))
        values[v] = {cell: (w.value if w.complete else None) for cell, w in ws.cells.items()}
        runs.append({"push_speed": v, **summary.to_json()})
    pairs = []
    for fast, slow in zip(speeds, speeds[1:]):
        diffs = [(cell, values[fast][cell], values[slow][cell]) for cell in values[fast]
                 if values[fast][cell] is not None and values[slow].get(cell) is not None]
        moved = [(c, a, b) for c, a, b in diffs if abs(a - b) > 1e-9]
        beyond = [(c, a, b) for c, a, b in moved if abs(a - b) > grid.xc_step + 1e-9]
        pairs.append({
            "from": fast, "to": slow, "cells": len(diffs), "changed": len(moved),
            "changed_beyond_one_step": len(beyond),
            "max_change": max((abs(a - b) for _, a, b in moved), default=0.0),
            "certified": not beyond,
            "largest": [{"cell": list(c), "fast": a, "slow": b}
                        for c, a, b in sorted(moved, key=lambda m: -abs(m[1] - m[2]))[:10]],
        })
    return {"grid": {"phi_step_deg": grid.phi_step_deg, "k_ratios": list(grid.k_ratios), "radii": list(grid.radii),
                     "mu": grid.mu, "xc_step": grid.xc_step}, "speeds": list(speeds), "runs": runs, "pairs": pairs}
