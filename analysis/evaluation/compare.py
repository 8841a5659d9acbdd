"""Agreement between two backends: outcome confusion matrix and (xc)max agreement.

Both are computed under one reading on the trials and designs both backends
have: a trial is matched on (design, object, scenario); a design's (xc)max is
compared where both scans are complete.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from compliant_grasp.models import ClosureReading, FingersOption, Outcome

from .workspace import Scans, Workspace

LABELS = tuple(o.value for o in Outcome) + ("error",)

Cell = tuple  # (phi1_deg, phi2_deg, k_ratio, r)


def non_degenerate(cell: Cell) -> bool:
    """Not on the degenerate edges phi1 = 0 or phi2 = 0 (problem.md section 2, item 5: tiny perturbations
    change their outcome), which the report keeps but also leaves out of a second agreement figure."""
    return cell[0] > 0.0 and cell[1] > 0.0


@dataclass(frozen=True)
class Confusion:
    """counts[a][b]: matched trials with outcome a on the first backend and b on the second."""

    first: str
    second: str
    reading: str
    fingers: str
    counts: dict[str, dict[str, int]]

    @property
    def total(self) -> int:
        return sum(sum(row.values()) for row in self.counts.values())

    @property
    def agreeing(self) -> int:
        return sum(self.counts[a][a] for a in LABELS)

    @property
    def agreement(self) -> float:
        return self.agreeing / self.total if self.total else float("nan")

    def to_json(self) -> dict:
        return {"first": self.first, "second": self.second, "closure": self.reading, "fingers": self.fingers,
                "matched_trials": self.total, "agreeing": self.agreeing, "agreement": self.agreement,
                "counts": self.counts}


def _label(outcome: Outcome | None) -> str:
    return "error" if outcome is None else outcome.value


def confusion(a: Scans, b: Scans, reading: ClosureReading = ClosureReading(None),
              fingers: FingersOption = FingersOption.INDEPENDENT, keep: Callable[[Cell], bool] | None = None) -> Confusion:
    """The outcome confusion matrix over every trial stored for both backends (of the cells keep accepts)."""
    counts = {x: {y: 0 for y in LABELS} for x in LABELS}
    for cell, _, ta, tb in a.matched(b):
        if keep is not None and not keep(cell):
            continue
        oa = ta.trial().outcome_under(reading, fingers)[0]
        ob = tb.trial().outcome_under(reading, fingers)[0]
        counts[_label(oa)][_label(ob)] += 1
    return Confusion(a.backend, b.backend, reading.name, fingers.value, counts)


@dataclass(frozen=True)
class Disagreement:
    phi1_deg: float
    phi2_deg: float
    k_ratio: float
    r: float
    xc_max: tuple[float | None, float | None]
    outcome_beyond: tuple[str, str]

    @property
    def difference(self) -> float:
        return abs((self.xc_max[0] or 0.0) - (self.xc_max[1] or 0.0))

    def to_json(self) -> dict:
        return {"phi1_deg": self.phi1_deg, "phi2_deg": self.phi2_deg, "k_ratio": self.k_ratio, "r": self.r,
                "xc_max": list(self.xc_max), "outcome_beyond": list(self.outcome_beyond),
                "difference": self.difference}


@dataclass(frozen=True)
class XcMaxAgreement:
    """Share of designs whose (xc)max agrees within 0.01 and 0.02 [l] (None counted as 0)."""

    first: str
    second: str
    designs: int
    within_001: int
    within_002: int
    largest: tuple[Disagreement, ...]

    @property
    def share_001(self) -> float:
        return self.within_001 / self.designs if self.designs else float("nan")

    @property
    def share_002(self) -> float:
        return self.within_002 / self.designs if self.designs else float("nan")

    def to_json(self) -> dict:
        return {"first": self.first, "second": self.second, "designs_compared": self.designs,
                "within_0.01": self.within_001, "within_0.02": self.within_002,
                "share_within_0.01": self.share_001, "share_within_0.02": self.share_002,
                "largest_disagreements": [d.to_json() for d in self.largest]}


def xc_max_agreement(a: Workspace, b: Workspace, n_largest: int = 10,
                     keep: Callable[[Cell], bool] | None = None) -> XcMaxAgreement:
    """Compare two workspaces design by design (the cells keep accepts); list the n largest differences."""
    diffs = []
    for cell, wa in a.cells.items():
        if keep is not None and not keep(cell):
            continue
        wb = b.cells.get(cell)
        if wb is None or not (wa.complete and wb.complete):
            continue
        diffs.append(Disagreement(*cell, (wa.xc_max, wb.xc_max), (_label(wa.outcome_beyond), _label(wb.outcome_beyond))))
    # 1e-6 absorbs the float rounding of grid values (multiples of 0.01)
    within_001 = sum(d.difference <= 0.01 + 1e-6 for d in diffs)
    within_002 = sum(d.difference <= 0.02 + 1e-6 for d in diffs)
    largest = tuple(sorted((d for d in diffs if d.difference > 1e-6), key=lambda d: -d.difference)[:n_largest])
    return XcMaxAgreement(a.backend, b.backend, len(diffs), within_001, within_002, largest)
