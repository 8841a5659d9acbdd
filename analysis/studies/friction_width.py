"""Two studies the paper left open, both analytic and both from the result store.

**Friction** (the paper remarks informally that friction barely changes the
workspace): the design grid is swept at each ``mu`` (the store keeps every
sweep, so a rerun solves nothing), and each mu's workspace is compared with the
reference mu's (the paper's 2) design by design: the panel maxima and where
they lie, the mean and largest change of (xc)max, and the share of designs
whose (xc)max stays within 0.02 [l].

**Width-normalised workspace** (the paper's suggestion): (xc)max/l rewards a
wide rest pose for free. Normalised by the grasper's overall rest width
``W = 2 reach`` (``reach`` = :func:`models.rest_reach`, the outermost x of one
rest finger), the capture width ``2 (xc)max`` becomes ``(xc)max / reach``: the
share of the grasper's own width over which a centred object is captured.
Designs with ``reach < MIN_REACH`` (phi1 near 90 deg: a grasper with no width)
are left out (NaN). The study reports where the optimum lies under this
measure against the link-length one.

Both use one closure reading and fingers option (default: problem.md's default,
``two_point`` and ``independent``), named in every output.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, FingerDesign, FingersOption, Scenario, SweepGrid, rest_reach,
)

from compliant_grasp.analysis.store import ResultStore, write_text_atomic
from compliant_grasp.analysis.runs import analytic_runner, run_sweep
from compliant_grasp.analysis.evaluation.workspace import Workspace, load_scans, workspace

FRICTIONS = (0.2, 0.5, 1.0, 2.0)
REFERENCE_MU = 2.0
STUDY_GRID = SweepGrid(phi_step_deg=10.0)  # 55 designs per panel: a few minutes per mu on 2 cores
AGREE = 0.02  # [l]: two scan steps
MIN_REACH = 0.05  # [l]


def _panel_json(ws: Workspace, k: float, r: float, values=None) -> dict:
    """A panel's (n, n) array over (phi1 rows, phi2 columns) [l] (NaN as None), its angles and maximum."""
    arr, angles = ws.panel_array(k, r) if values is None else values
    finite = arr[np.isfinite(arr)]
    best = float(finite.max()) if finite.size else math.nan
    at = [(float(angles[i]), float(angles[j])) for i, j in zip(*np.nonzero(np.isfinite(arr) & (arr >= best - 1e-9)))]
    return {"k_ratio": k, "r": r, "max": best, "at": at, "angles": angles.tolist(),
            "values": [[None if not np.isfinite(v) else float(v) for v in row] for row in arr]}


def sweep_mu(store: ResultStore, grid: SweepGrid, mu: float, scenario: Scenario | None = None,
             stream=None):
    """Sweep the grid at friction mu on the analytic backend (what the store lacks); (that grid, its Scans)."""
    g = SweepGrid(grid.phi_step_deg, grid.k_ratios, grid.radii, mu, grid.xc_step)
    runner = analytic_runner()
    summary = run_sweep(g, runner, store, scenario, stream=stream)
    if stream is not None:
        stream.write(summary.line() + f" (mu={mu:g})\n")
    return g, load_scans(store, "analytic", g, options=runner.options)


@dataclass(frozen=True)
class FrictionStudy:
    """Each mu's workspace against the reference mu's (see the module docstring); JSON-ready numbers."""

    reading: str
    fingers: str
    grid: str
    mus: tuple[float, ...]
    reference_mu: float
    panels: dict  # mu -> list of panel dicts (_panel_json)
    changes: dict  # mu -> {mean_abs, max_abs, share_within, designs, largest}

    def to_json(self) -> dict:
        return {"reading": self.reading, "fingers": self.fingers, "grid": self.grid, "mus": list(self.mus),
                "reference_mu": self.reference_mu, "agree_within": AGREE,
                "panels": {str(m): v for m, v in self.panels.items()},
                "changes": {str(m): v for m, v in self.changes.items()}}


def _grid_text(grid: SweepGrid) -> str:
    return (f"phi step {grid.phi_step_deg:g} deg, xc step {grid.xc_step:g}, k1/k2 "
            f"{', '.join(f'{k:g}' for k in grid.k_ratios)}, r/l {', '.join(f'{r:g}' for r in grid.radii)}")


def friction_study(store: ResultStore, grid: SweepGrid = STUDY_GRID, mus: Sequence[float] = FRICTIONS,
                   reading: ClosureReading = TWO_POINT, fingers: FingersOption = FingersOption.INDEPENDENT,
                   reference_mu: float = REFERENCE_MU, stream=None) -> FrictionStudy:
    """Sweep every mu (and the reference) into the store, then compare their workspaces design by design."""
    stream = stream if stream is not None else sys.stderr
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    mus = tuple(sorted(set(float(m) for m in mus) | {float(reference_mu)}))
    spaces = {}
    for mu in mus:
        _, scans = sweep_mu(store, grid, mu, stream=stream)
        spaces[mu] = workspace(scans, reading, fingers)
    ref = spaces[reference_mu]
    panels, changes = {}, {}
    for mu, ws in spaces.items():
        panels[mu] = [_panel_json(ws, k, r) for r in grid.radii for k in grid.k_ratios]
        diffs = []
        for cell, w in ws.cells.items():
            wr = ref.cells.get(cell)
            if w.complete and wr is not None and wr.complete:
                diffs.append((abs(w.value - wr.value), cell, w.value, wr.value,
                              w.outcome_beyond.value if w.outcome_beyond else "error",
                              wr.outcome_beyond.value if wr.outcome_beyond else "error"))
        d = np.array([x[0] for x in diffs]) if diffs else np.zeros(0)
        by_r = {}
        for r in grid.radii:
            dr = np.array([x[0] for x in diffs if x[1][3] == r])
            by_r[str(r)] = {"mean_abs": float(dr.mean()) if dr.size else None,
                            "share_within": float((dr <= AGREE + 1e-6).mean()) if dr.size else None}
        changes[mu] = {
            "designs": int(d.size), "mean_abs": float(d.mean()) if d.size else None,
            "max_abs": float(d.max()) if d.size else None,
            "share_within": float((d <= AGREE + 1e-6).mean()) if d.size else None,
            "outcome_beyond_changed": int(sum(x[4] != x[5] for x in diffs)),
            "by_radius": by_r,
            "largest": [{"phi1_deg": c[0], "phi2_deg": c[1], "k_ratio": c[2], "r": c[3], "xc_max": v,
                         "xc_max_reference": vr, "outcome_beyond": ob, "outcome_beyond_reference": obr}
                        for _, c, v, vr, ob, obr in sorted(diffs, key=lambda x: -x[0])[:8] if _ > 1e-6],
        }
    return FrictionStudy(reading.name, fingers.value, _grid_text(grid), mus, float(reference_mu), panels, changes)


def normalised_array(ws: Workspace, k: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """(xc)max / reach over (phi1 rows, phi2 columns) [-], NaN where invalid, missing or reach < MIN_REACH."""
    arr, angles = ws.panel_array(k, r)
    out = np.full_like(arr, np.nan)
    for i, p1 in enumerate(angles):
        for j, p2 in enumerate(angles):
            if np.isfinite(arr[i, j]):
                reach = rest_reach(FingerDesign(float(p1), float(p2), k))
                if reach >= MIN_REACH:
                    out[i, j] = arr[i, j] / reach
    return out, angles


@dataclass(frozen=True)
class WidthStudy:
    """The workspace per unit rest width against per unit link length, each panel's optimum under both."""

    reading: str
    fingers: str
    grid: str
    mu: float
    panels: list  # per panel: {"link": panel dict, "width": panel dict}

    def to_json(self) -> dict:
        return {"reading": self.reading, "fingers": self.fingers, "grid": self.grid, "mu": self.mu,
                "min_reach": MIN_REACH, "panels": self.panels}


def width_study(store: ResultStore, grid: SweepGrid = STUDY_GRID, reading: ClosureReading = TWO_POINT,
                fingers: FingersOption = FingersOption.INDEPENDENT, stream=None) -> WidthStudy:
    """Sweep the grid at its mu (what the store lacks), then normalise each design's (xc)max by its reach."""
    stream = stream if stream is not None else sys.stderr
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    _, scans = sweep_mu(store, grid, grid.mu, stream=stream)
    ws = workspace(scans, reading, fingers)
    panels = [{"link": _panel_json(ws, k, r), "width": _panel_json(ws, k, r, normalised_array(ws, k, r))}
              for r in grid.radii for k in grid.k_ratios]
    return WidthStudy(reading.name, fingers.value, _grid_text(grid), grid.mu, panels)


def write_json(study, path) -> None:
    """Save a study's JSON for the report; the folder is created."""
    import json
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(study.to_json(), indent=1, default=str))
