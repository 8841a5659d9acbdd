"""The analytic solver over a whole design grid (problem.md section 5), fast: cells in parallel processes.

A *cell* is one design and one object radius; its scan runs xc from outside in
(pruned by geometry, :func:`models.xc_scan`) until every requested reading has
found its first success. Each cell's trials carry both fingers' full results
(paths included), so a store can persist them and any reading can reclassify
them later.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, FingerDesign, FingersOption, Scenario, SweepGrid, TrialResult, XcMax,
)

from .trials import DEFAULT_OPTIONS, SolverOptions, scan_trials

DEFAULT_READINGS = ((TWO_POINT, FingersOption.INDEPENDENT),)


@dataclass(frozen=True)
class CellScan:
    """One cell's scan: the trials solved (outermost xc first) and one XcMax per requested reading.

    readings: the (closure reading, fingers option) pairs, in the order of xcmax.
    """

    design: FingerDesign
    r: float
    trials: tuple[TrialResult, ...]
    readings: tuple[tuple[ClosureReading, FingersOption], ...]
    xcmax: tuple[XcMax, ...]


def _cells(grid: SweepGrid) -> list[tuple[FingerDesign, float]]:
    return [(d, r) for r in grid.radii for d in grid.designs()]


def _scan_chunk(args) -> list[CellScan]:
    cells, scenario, readings, options, step = args
    out = []
    for design, r in cells:
        trials, maxes = scan_trials(design, r, scenario, readings, options, step)
        out.append(CellScan(design, r, tuple(trials), readings, tuple(maxes)))
    return out


def scan_grid(grid: SweepGrid = SweepGrid(), scenario: Scenario | None = None,
              options: SolverOptions | None = None,
              readings: Sequence[tuple[ClosureReading, FingersOption]] = DEFAULT_READINGS,
              workers: int | None = None, chunk: int = 8,
              progress: Callable[[int, int], None] | None = None) -> Iterator[CellScan]:
    """Scan every cell of grid; yields CellScans as they finish (not in grid order when workers > 1).

    scenario: mu is taken from the grid (the paper's 2); the link-1 policy and
        the rest from scenario (default Scenario()).
    workers: processes (default: the CPU count); 1 runs in this process.
    progress: called with (cells done, cells in all) after each chunk.
    """
    base = scenario or Scenario()
    scenario = base.replace(mu=grid.mu)
    options = options or DEFAULT_OPTIONS
    readings = tuple((ClosureReading.parse(c), FingersOption.parse(f)) for c, f in readings)
    cells = _cells(grid)
    chunks = [(cells[i:i + chunk], scenario, readings, options, grid.xc_step) for i in range(0, len(cells), chunk)]
    workers = workers or os.cpu_count() or 1
    done = 0
    if workers == 1:
        results = map(_scan_chunk, chunks)
        pool = None
    else:
        pool = ProcessPoolExecutor(max_workers=workers)
        results = pool.map(_scan_chunk, chunks)
    try:
        for batch in results:
            done += len(batch)
            yield from batch
            if progress is not None:
                progress(done, len(cells))
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)


@dataclass(frozen=True)
class GridSummary:
    """Counts and timing of a grid scan."""

    cells: int
    trials: int
    seconds: float

    @property
    def trials_per_s(self) -> float:
        return self.trials / self.seconds if self.seconds > 0 else math.inf


def run_grid(grid: SweepGrid = SweepGrid(), **kwargs) -> tuple[list[CellScan], GridSummary]:
    """The whole grid at once, with its wall time (the bench and the step-size certification use this)."""
    t0 = time.perf_counter()
    scans = list(scan_grid(grid, **kwargs))
    seconds = time.perf_counter() - t0
    return scans, GridSummary(len(scans), sum(len(s.trials) for s in scans), seconds)


@dataclass(frozen=True)
class StepCertificate:
    """The step-size certificate: does halving the solver's steps change anything on a grid?

    outcome_changes: (design, r, xc, finger, ending at options, ending halved)
        for every finger push whose ending differs, on the xc values both scans solved.
    xcmax_changes: (design, r, xc_max at options, xc_max halved) where they differ.
    max_dtheta_deg: the largest change of th1 or th2 at a two-point contact [deg].
    trials: the trials compared.
    """

    options: SolverOptions
    outcome_changes: tuple
    xcmax_changes: tuple
    max_dtheta_deg: float
    trials: int

    @property
    def certified(self) -> bool:
        return not self.outcome_changes and not self.xcmax_changes and self.max_dtheta_deg < 0.01


def certify_step(grid: SweepGrid = SweepGrid(), options: SolverOptions = DEFAULT_OPTIONS, **kwargs) -> StepCertificate:
    """Scan grid at options and at options.halved() and compare every trial both solved."""
    coarse = {(s.design, s.r): s for s in scan_grid(grid, options=options, **kwargs)}
    fine = {(s.design, s.r): s for s in scan_grid(grid, options=options.halved(), **kwargs)}
    changes, xchanges = [], []
    dmax = 0.0
    trials = 0
    for key, a in coarse.items():
        b = fine[key]
        if [m.xc_max for m in a.xcmax] != [m.xc_max for m in b.xcmax]:
            xchanges.append((key[0], key[1], [m.xc_max for m in a.xcmax], [m.xc_max for m in b.xcmax]))
        for ta, tb in zip(a.trials, b.trials):
            trials += 1
            for fa, fb in ((ta.right, tb.right), (ta.left, tb.left)):
                if fa.ending is not fb.ending or fa.status is not fb.status:
                    changes.append((key[0], key[1], ta.obj.xc, fa.finger.value, fa.ending.value, fb.ending.value))
                elif fa.ending.value == "two_point":
                    dmax = max(dmax, math.degrees(max(abs(fa.theta1 - fb.theta1), abs(fa.theta2 - fb.theta2))))
    return StepCertificate(options, tuple(changes), tuple(xchanges), dmax, trials)
