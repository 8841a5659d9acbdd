"""The reading study of problem.md section 3: how the paper's results depend on the named readings.

For each backend, closure reading, link-1 policy and fingers option: the nine
panels' maxima of (xc)max, where the optimum lies, and the claim verdicts of
problem.md section 6; and the threshold curve, (xc)max of the paper's named designs at
r/l = 0.9 against beta_min from 0 to 90 deg. Everything is reclassified from
stored trials; only ``actuate`` has its own (stored) sweep. The analytic
backend has rows for each jam rule (problem.md section 2, item 4) stored; each
row names its rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from compliant_grasp.models import ClosureReading, FingersOption, JamRule, Link1Policy, SweepGrid

from .claims import ClaimResult, evaluate
from .workspace import Scans, Workspace, workspace

READINGS = (ClosureReading(None), ClosureReading(45.0), ClosureReading(60.0), ClosureReading(75.0),
            ClosureReading(90.0))
THRESHOLDS_DEG = tuple(float(b) for b in range(0, 91, 5))
NAMED_DESIGNS = ((25.0, 45.0), (10.0, 25.0), (25.0, 40.0))
# The paper's values at r/l = 0.9: (25, 45) lies in the optimum region whose maximum is about 0.45
# (the 0.40 contour just below it is "11 % lower"); the two Figure 5 examples are limited "around 0.40".
PAPER_XC_MAX = {(25.0, 45.0): 0.45, (10.0, 25.0): 0.40, (25.0, 40.0): 0.40}


@dataclass(frozen=True)
class StudyRow:
    """One reading's results on one backend."""

    backend: str
    policy: Link1Policy
    reading: ClosureReading
    fingers: FingersOption
    maxima: dict[tuple[float, float], tuple[float, list[tuple[float, float]]]]  # (k, r) -> (max, designs)
    claims: list[ClaimResult]
    complete_share: float  # share of the grid's scans complete under this reading
    workspace: Workspace = field(repr=False, compare=False)
    jam_rule: JamRule = JamRule.SNAP

    @property
    def holds(self) -> int:
        return sum(c.verdict is True for c in self.claims)

    def to_json(self) -> dict:
        return {"backend": self.backend, "link1_policy": self.policy.value, "jam_rule": self.jam_rule.value,
                "closure": self.reading.name,
                "fingers": self.fingers.value, "claims_holding": self.holds,
                "complete_share": self.complete_share,
                "maxima": [{"k_ratio": k, "r": r, "xc_max": v, "at": [list(d) for d in ds]}
                           for (k, r), (v, ds) in self.maxima.items()],
                "claims": {c.id: c.verdict_text for c in self.claims}}


def study_row(ws: Workspace) -> StudyRow:
    maxima = {(k, r): ws.maximum(k, r) for r in ws.grid.radii for k in ws.grid.k_ratios}
    share = sum(w.complete for w in ws.cells.values()) / len(ws.cells) if ws.cells else 0.0
    return StudyRow(ws.backend, ws.policy, ws.reading, ws.fingers, maxima, evaluate(ws), share, ws, ws.jam_rule)


def reading_study(scans: list[Scans], readings=READINGS, fingers=tuple(FingersOption)) -> list[StudyRow]:
    """One row per (scans: backend, policy and jam rule) x reading x fingers option."""
    return [study_row(workspace(s, reading, f)) for s in scans for reading in readings for f in fingers]


@dataclass(frozen=True)
class ThresholdCurve:
    """(xc)max [l] (None drawn as 0) of one named design against beta_min [deg] on one backend and jam rule."""

    backend: str
    design: tuple[float, float]
    k_ratio: float
    r: float
    thresholds_deg: tuple[float, ...]
    xc_max: tuple[float, ...]
    jam_rule: JamRule = JamRule.SNAP

    def to_json(self) -> dict:
        return {"backend": self.backend, "jam_rule": self.jam_rule.value, "phi1_deg": self.design[0], "phi2_deg": self.design[1],
                "k_ratio": self.k_ratio, "r": self.r, "beta_min_deg": list(self.thresholds_deg),
                "xc_max": list(self.xc_max), "paper_xc_max": PAPER_XC_MAX.get(self.design)}


def named_cells(grid: SweepGrid, r: float = 0.9, designs=NAMED_DESIGNS) -> list[tuple[float, float, float, float]]:
    """The paper's named designs at r/l = r, every stiffness ratio of the grid, as cells (phi1, phi2, k_ratio, r):
    their engine scans run whole (not cut at the first success), for the threshold curves."""
    return [(p1, p2, k, r) for k in grid.k_ratios for p1, p2 in designs]


def threshold_curves(scans: Scans, r: float = 0.9, designs=NAMED_DESIGNS, thresholds=THRESHOLDS_DEG,
                     fingers: FingersOption = FingersOption.INDEPENDENT) -> list[ThresholdCurve]:
    """The threshold curve of each named design at every stiffness ratio of the grid."""
    if r not in scans.grid.radii:
        return []
    cells = named_cells(scans.grid, r, designs)
    values = {c: [] for c in cells}
    for b in thresholds:
        ws = workspace(scans, ClosureReading(b), fingers, only=cells)
        for c in cells:
            w = ws.cells.get(c)
            values[c].append(w.value if w is not None and w.complete else np.nan)
    return [ThresholdCurve(scans.backend, (c[0], c[1]), c[2], r, tuple(thresholds), tuple(values[c]), scans.jam_rule)
            for c in cells if c in values and any(np.isfinite(values[c]))]
