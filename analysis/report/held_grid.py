"""The grid a report is made on, named from what the store holds: the label of every figure and the page.

The report draws the cells of the grid it was asked for; the store may hold a
coarser grid, a finer xc step, or several grids. The label describes the trials
of the asked grid's cells that the store holds: their phi step (the largest
step on which every stored design lies), xc step (the step of each stored xc
scan), k1/k2 and r/l values, and how many of that grid's scans are there; when
the scans differ in xc step it names each grid.
"""

from __future__ import annotations

import math
from collections import defaultdict

from compliant_grasp.analysis.store import StoredTrial
from compliant_grasp.models import SweepGrid, grid_label

_UNIT = 1e-6  # [deg] and [l]: steps are found on this lattice


def _ticks(value: float) -> int:
    return int(round(value / _UNIT))


def _xc_step(xcs: set[float]) -> int | None:
    """A scan's xc step in ticks (the smallest gap between its values), or None for a single value."""
    ticks = sorted({_ticks(x) for x in xcs})
    gaps = [b - a for a, b in zip(ticks, ticks[1:]) if b > a]
    return min(gaps) if gaps else None


def _cells(rows: dict[str, list[StoredTrial]], grid: SweepGrid) -> dict[tuple, set[float]]:
    """(phi1, phi2, k1/k2, r/l) of the asked grid -> the xc values stored there (any backend), at its mu."""
    angles = {(_ticks(a), _ticks(b)) for a, b in grid.angles()}
    ks, rs = {_ticks(k) for k in grid.k_ratios}, {_ticks(r) for r in grid.radii}
    cells: dict[tuple, set[float]] = defaultdict(set)
    for trials in rows.values():
        for t in trials:
            d = t.design
            key = (_ticks(d.phi1_deg), _ticks(d.phi2_deg), _ticks(d.k_ratio), _ticks(t.obj.r))
            if key[:2] in angles and key[2] in ks and key[3] in rs and t.scenario.mu == grid.mu:
                cells[key].add(t.obj.xc)
    return cells


def _grid_of(cells: dict[tuple, set[float]], mu: float, step: int) -> tuple[SweepGrid, int]:
    """The grid the cells lie on (see the module docstring) and how many scans it has."""
    phi = math.gcd(_ticks(90.0), *(a for c in cells for a in c[:2]))
    ks = tuple(sorted({c[2] * _UNIT for c in cells}))
    rs = tuple(sorted({c[3] * _UNIT for c in cells}))
    g = SweepGrid(round(phi * _UNIT, 6), tuple(round(k, 6) for k in ks), tuple(round(r, 6) for r in rs), mu,
                  round(step * _UNIT, 6))
    return g, len(g.designs()) * len(g.radii)


def held_label(rows: dict[str, list[StoredTrial]], grid: SweepGrid) -> str:
    """The label of the trials of grid's cells the store holds (see the module docstring)."""
    cells = _cells(rows, grid)
    by_step: dict[int, dict] = defaultdict(dict)
    for cell, xcs in cells.items():
        step = _xc_step(xcs)
        if step is not None:
            by_step[step][cell] = xcs
    if not by_step:
        return f"{grid_label(grid)}; the store holds no xc scan of it"
    labels = []
    for step, group in sorted(by_step.items(), reverse=True):
        try:
            held, scans = _grid_of(group, grid.mu, step)
        except Exception:  # a step no SweepGrid takes (outside the bounds): name the asked grid
            return grid_label(grid)
        part = grid_label(held)
        if len(group) < scans:
            part += f", {len(group)} of its {scans} scans stored"
        labels.append(part)
    if len(labels) == 1:
        return labels[0]
    return "several grids in the store: " + "; ".join(labels)
