"""The engine's push speed and time step, certified on a sub-grid: every cell's (xc)max at a setting and at half of it.

The convergence study (:mod:`sim.convergence`) picks the settings on six fixed
trials; this checks the pick where it matters, on whole xc scans: a setting is
certified on a grid when halving it moves no cell's (xc)max (default reading)
by more than one xc step. The push speed is halved first, at the first time
step; then the time step, at the chosen speed (the coarsest from which every
further halving is certified, the rule of the six-trial study). Each verdict
is given twice: over every cell, and off the degenerate edges (phi1 = 0 or
phi2 = 0, problem.md section 2 item 5), where the straight finger's knee
bifurcation flips its branch with any perturbation, the push speed among
them. Each setting's trials go to a store of their own, so the main store
never mixes settings.
"""

from __future__ import annotations

from pathlib import Path

from compliant_grasp.models import EngineOptions, Scenario, Status, SweepGrid
from compliant_grasp.sim.convergence import coarsest

from compliant_grasp.analysis.evaluation.compare import non_degenerate
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.runs import engine_runner, run_sweep
from compliant_grasp.analysis.evaluation.workspace import load_scans, workspace


def store_name(push_speed: float, timestep: float) -> str:
    """The file of one setting's store inside the certificate's folder."""
    return f"speed_{push_speed:g}_dt_{timestep:g}.sqlite"


def certify_settings(grid: SweepGrid, speeds: list[float], folder, timesteps: list[float] | None = None,
                     engine: EngineOptions | None = None, stream=None) -> dict:
    """Sweep the grid (engine, push policy) at each speed, then at each time step; compare each level with the next."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    engine = engine or EngineOptions()
    timesteps = list(timesteps or [engine.timestep])
    values, runs = {}, []

    def level(v: float, dt: float) -> dict:
        if (v, dt) not in values:
            with ResultStore(folder / store_name(v, dt)) as store:
                summary = run_sweep(grid, engine_runner(engine.replace(timestep=dt)), store,
                                    scenario=Scenario(push_speed=v), stream=stream)
                rows = store.trials("engine")
                ws = workspace(load_scans(store, "engine", grid, trials=rows))
                current = [t for t in rows if t.version == store.version_of("engine")]
            values[v, dt] = {cell: (w.value if w.complete else None) for cell, w in ws.cells.items()}
            # the stored figures describe the setting's whole sweep, also when this call resumed it
            stored = {"stored_trials": len(current),
                      "stored_errors": sum(Status.ERROR in (t.right.status, t.left.status) for t in current)}
            runs.append({"push_speed": v, "timestep": dt, **stored, **summary.to_json()})
        return values[v, dt]

    pairs = [_pair(grid, "push_speed", (fast, timesteps[0]), (slow, timesteps[0]),
                   level(fast, timesteps[0]), level(slow, timesteps[0]))
             for fast, slow in zip(speeds, speeds[1:])]
    chosen = coarsest(speeds, [p["certified"] for p in pairs])
    chosen_off_edge = coarsest(speeds, [p["certified_off_degenerate_edge"] for p in pairs])
    pairs += [_pair(grid, "timestep", (chosen, coarse), (chosen, fine), level(chosen, coarse), level(chosen, fine))
              for coarse, fine in zip(timesteps, timesteps[1:])]
    return {"grid": {"phi_step_deg": grid.phi_step_deg, "k_ratios": list(grid.k_ratios), "radii": list(grid.radii),
                     "mu": grid.mu, "xc_step": grid.xc_step}, "speeds": list(speeds), "timesteps": timesteps,
            "chosen_speed": chosen, "chosen_speed_off_degenerate_edge": chosen_off_edge, "runs": runs, "pairs": pairs}


def _pair(grid: SweepGrid, halved: str, coarse: tuple, fine: tuple, a_values: dict, b_values: dict) -> dict:
    """One halving: how many cells' (xc)max moved, and by more than one xc step."""
    diffs = [(cell, a_values[cell], b_values[cell]) for cell in a_values
             if a_values[cell] is not None and b_values.get(cell) is not None]
    moved = [(c, a, b) for c, a, b in diffs if abs(a - b) > 1e-9]
    beyond = [(c, a, b) for c, a, b in moved if abs(a - b) > grid.xc_step + 1e-9]
    off_edge = [c for c, _, _ in diffs if non_degenerate(c)]
    beyond_off_edge = [c for c, _, _ in beyond if non_degenerate(c)]
    return {
        "halved": halved, "from": list(coarse), "to": list(fine), "cells": len(diffs), "changed": len(moved),
        "changed_beyond_one_step": len(beyond),
        "max_change": max((abs(a - b) for _, a, b in moved), default=0.0),
        "certified": bool(diffs) and not beyond,  # no cell compared certifies nothing
        "cells_off_degenerate_edge": len(off_edge),
        "changed_beyond_one_step_off_degenerate_edge": len(beyond_off_edge),
        "certified_off_degenerate_edge": bool(off_edge) and not beyond_off_edge,
        "largest": [{"cell": list(c), "coarse": a, "fine": b}
                    for c, a, b in sorted(moved, key=lambda m: -abs(m[1] - m[2]))[:10]],
    }
