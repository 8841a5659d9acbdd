"""The held workspace (problem.md section 8): per design, the largest xc whose grasp holds under a criterion.

A *criterion* judges one grasp test (:class:`GraspRow`): ``form`` (held by the
rigid hold with mu = 0), ``force`` (held by the rigid hold with the scenario's mu;
every form-closed grasp is force-closed too), or ``strength>=S`` (the compliant
hold's strength, in units of grip torque over l, at least S). A push in which the
object touches no finger has no grasp test and holds under no criterion.

The scan is the paper's (problem.md section 5.2) with "held" for "success": xc
from outside in, the first held value is ``(xc)max``. The outcome just outside
(Figure 5) is how the push there ended, with a capture (two-point contact) whose
grasp does not hold counted as ``incomplete_closure``: the held criterion is the
closure reading in use. The result is a :class:`Workspace`, so the claims of
problem.md section 6 (:func:`.claims.evaluate`) and the report's Figure 4 and 5
drawing take it as they take any other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.models import ContactSite, FingersOption, Link1Policy, Outcome, SweepGrid, xc_max_from, xc_scan

from .grasp_readings import STRENGTH_LEVELS  # the compliant strength levels [grip torque / l], shared with the readings
from .workspace import CellWorkspace, Workspace

# the stopping rules measured, each a view of one stored rule's engine tests (problem.md section 8.1):
# - ``two_point``, the paper's: grasp only at a capture (the push_end tests whose push captured);
# - ``push_end``: grasp wherever the push ends (capture, deflection limit or jam), which for a push that never
#   captures is pushing on to the deflection limit;
# - ``deflection_limit``: push on past a capture too, to the deflection limit, a jam or a release, and grasp there
#   (its own stored tests; a push that never captured has the push_end test)
STOP_RULES = ("two_point", "push_end", "deflection_limit")
PAPER_STOP_RULE = STOP_RULES[0]
STORED_RULE = "push_end"  # the stopping point of the grasp tests the first two views read
PUSH_ON_RULE = "deflection_limit"  # the push-on rule, stored as its own rows
STORED_RULES = (STORED_RULE, PUSH_ON_RULE)  # the stop rules a grasp row is stored under
SOURCE_RULE = {"two_point": STORED_RULE, "push_end": STORED_RULE, PUSH_ON_RULE: PUSH_ON_RULE}


def views_of(stored_rule: str) -> tuple[str, ...]:
    """The stopping rules (views) read from one stored rule's rows."""
    return tuple(v for v in STOP_RULES if SOURCE_RULE[v] == stored_rule)


@dataclass(frozen=True)
class HeldCriterion:
    """What a grasp test must show to count as held.

    kind: ``form``, ``force`` or ``strength``; level: the least strength for ``strength`` [grip torque / l].
    """

    kind: str
    level: float | None = None

    def __post_init__(self):
        if self.kind not in ("form", "force", "strength"):
            raise ValueError(f"HeldCriterion.kind={self.kind!r}; valid: form, force, strength")
        if (self.kind == "strength") != (self.level is not None):
            raise ValueError("HeldCriterion.level is given exactly for kind 'strength'")

    @property
    def name(self) -> str:
        return self.kind if self.level is None else f"strength>={self.level:g}"

    def holds(self, g: GraspRow, view: str = STORED_RULE) -> bool:
        """Whether the grasp tests a stopping rule's view counts show this criterion (never for an untested push
        or an engine error)."""
        if not g.tested or not g.ok:
            return False
        verdict, strength = g.judged(view)
        if self.kind == "form":
            return verdict == "form"
        if self.kind == "force":
            return verdict in ("form", "force")
        return not math.isnan(strength) and strength >= self.level - 1e-12


def criteria(levels: Sequence[float] = STRENGTH_LEVELS) -> tuple[HeldCriterion, ...]:
    """form, force and strength at each level, in that order."""
    return (HeldCriterion("form"), HeldCriterion("force"), *(HeldCriterion("strength", float(s)) for s in levels))


def held_outcome(g: GraspRow, criterion: HeldCriterion, view: str = STORED_RULE) -> Outcome | None:
    """The trial's outcome with held for success: SUCCESS when held, else how the push ended (a capture that
    does not hold is incomplete_closure); None for an engine error in the push or the grasp test."""
    if g.push_outcome is None or not g.ok:
        return None
    if criterion.holds(g, view):
        return Outcome.SUCCESS
    return Outcome.INCOMPLETE_CLOSURE if g.push_outcome is Outcome.SUCCESS else g.push_outcome


@dataclass(frozen=True)
class HeldWorkspace(Workspace):
    """A :class:`Workspace` whose success is a held grasp; ``reading`` is the :class:`HeldCriterion`."""

    stop_rule: str = PAPER_STOP_RULE

    def label(self) -> str:
        return (f"{self.backend}, held={self.reading.name}, stop={self.stop_rule}, "
                f"link1_policy={self.policy.value}, jam_rule={self.jam_rule.value}")


Cell = tuple[float, float, float, float]


def scan_cell(ordered: Iterable[tuple[float, GraspRow]], criterion: HeldCriterion, full: bool,
              step: float, view: str = STORED_RULE) -> CellWorkspace:
    """One cell's held workspace from its grasp tests along the scan, outside in (up to the first missing value).

    full: whether the values given reach the end of the scan (xc = 0); a scan that stops before its first
    held value without reaching the end is incomplete.
    """
    xcs, outcomes, sites = [], [], []
    complete = full
    for xc, g in ordered:
        o = held_outcome(g, criterion, view)
        xcs.append(xc)
        outcomes.append(o)
        sites.append(g.first_contact)
        if o is Outcome.SUCCESS:
            complete = True
            break
    scan = xc_max_from(xcs, outcomes, step)
    i = len(scan.xcs) - (2 if scan.xc_max is not None else 1)
    beyond = xcs[i] if 0 <= i < len(xcs) else None
    site: ContactSite | None = sites[i] if beyond is not None else None
    return CellWorkspace(scan.xc_max, scan.outcome_beyond, beyond, site, complete)


def held_workspace(grid: SweepGrid, scans: dict[Cell, list[tuple[float, GraspRow]]], full: Callable[[Cell], bool],
                   criterion: HeldCriterion, stop_rule: str, backend: str = "engine") -> HeldWorkspace:
    """Every cell's held workspace under one criterion and stopping rule.

    scans: cell -> its grasp tests along the xc scan from outside in, up to the first value not tested.
    full: whether a cell's list reaches the scan's end.
    """
    cells = {c: scan_cell(ordered, criterion, full(c), grid.xc_step, stop_rule) for c, ordered in scans.items()}
    return HeldWorkspace(backend, Link1Policy.PUSH, criterion, FingersOption.INDEPENDENT, grid, cells,
                         stop_rule=stop_rule)


@dataclass(frozen=True)
class HeldMaxima:
    """The nine panels' maxima of one held workspace: (k, r) -> (max [l], designs)."""

    criterion: str
    stop_rule: str
    maxima: dict[tuple[float, float], tuple[float, list[tuple[float, float]]]] = field(default_factory=dict)
    named: dict[tuple[float, float, float], float | None] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"criterion": self.criterion, "stop_rule": self.stop_rule,
                "maxima": [{"k_ratio": k, "r": r, "xc_max": None if math.isnan(v) else v,
                            "at": [list(d) for d in ds]} for (k, r), (v, ds) in self.maxima.items()],
                "named": [{"phi1_deg": p1, "phi2_deg": p2, "k_ratio": k, "xc_max": v}
                          for (p1, p2, k), v in self.named.items()]}


def held_maxima(ws: HeldWorkspace, named: Sequence[tuple[float, float]] = ((25.0, 45.0), (10.0, 25.0), (25.0, 40.0)),
                r_named: float = 0.9) -> HeldMaxima:
    """Each panel's maximum and the named designs' (xc)max at r/l = r_named (None: not on the grid or incomplete)."""
    maxima = {(k, r): ws.maximum(k, r) for r in ws.grid.radii for k in ws.grid.k_ratios}
    values = {}
    for k in ws.grid.k_ratios:
        for p1, p2 in named:
            w = ws.cells.get((p1, p2, k, r_named))
            values[(p1, p2, k)] = w.value if w is not None and w.complete else None
    return HeldMaxima(ws.reading.name, ws.stop_rule, maxima, values)



@dataclass(frozen=True)
class HeldScans:
    """One stopping rule's grasp tests as xc scans: cell -> its tests from outside in (to the first gap)."""

    stop_rule: str
    grid: SweepGrid
    scans: dict[Cell, list[tuple[float, GraspRow]]]
    full: dict[Cell, bool]

    def workspace(self, criterion: HeldCriterion, backend: str = "engine") -> HeldWorkspace:
        return held_workspace(self.grid, self.scans, lambda c: self.full.get(c, False), criterion, self.stop_rule,
                              backend)

    @property
    def tests(self) -> list[GraspRow]:
        return [g for scan in self.scans.values() for _, g in scan]


def load_held_scans(rows: Iterable[GraspRow], grid: SweepGrid, stop_rule: str) -> HeldScans:
    """Group the stored grasp tests (of the grid's mu and the view's stored rule, :data:`SOURCE_RULE`) into the
    grid's xc scans, judged under one stopping rule's view (:data:`STOP_RULES`).

    Each cell keeps its values along :func:`models.xc_scan` from the outside in, up to the first value with no
    stored test; values the scan does not visit (off the grid's xc step) are left out.
    """
    by_cell: dict[Cell, dict[float, GraspRow]] = {}
    source = SOURCE_RULE[stop_rule]
    for g in rows:
        if g.stop_rule == source and g.scenario.mu == grid.mu:
            by_cell.setdefault(g.cell, {})[round(g.obj.xc, 9)] = g
    scans, full = {}, {}
    for design in grid.designs():
        for r in grid.radii:
            cell = (design.phi1_deg, design.phi2_deg, design.k_ratio, r)
            stored = by_cell.get(cell)
            if not stored:
                continue
            values = [float(x) for x in xc_scan(design, r, grid.xc_step)]
            ordered = []
            for x in values:
                g = stored.get(round(x, 9))
                if g is None:
                    break
                ordered.append((x, g))
            scans[cell], full[cell] = ordered, len(ordered) == len(values)
    return HeldScans(stop_rule, grid, scans, full)
