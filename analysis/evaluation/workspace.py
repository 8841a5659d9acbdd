"""Workspaces from stored trials: ``(xc)max`` of every design under any reading, without solving.

:func:`load_scans` groups one backend's stored trials into xc scans (one per
design and radius); :func:`workspace` classifies them under a closure reading
and fingers option through the shared :func:`models.combine_fingers` and
reduces each scan with the shared :func:`models.xc_max_from`.

With ``link1_policy=actuate`` a stored push trial without a link-1 first
contact stands for the actuate trial (see :mod:`.sweep`).
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from compliant_grasp.models import (
    ClosureReading, ContactSite, EngineScan, Ending, FingerDesign, FingersOption, JamRule, Link1Policy, Outcome,
    Scenario, SweepGrid, xc_max_from, xc_scan,
)

from compliant_grasp.analysis.store import ResultStore, StoredTrial, options_text
from compliant_grasp.models import actuate_reusable

from .fidelity import merge_scan

Cell = tuple[float, float, float, float]  # (phi1_deg, phi2_deg, k_ratio, r)


@dataclass(frozen=True)
class Scans:
    """One backend's stored trials as xc scans: cell -> {xc: trial}.

    backend, policy, jam_rule: what was loaded; options: the backend options text the rows share.
    grid: the grid the scans are checked against (xc step, radii, ratios, angles).
    """

    backend: str
    policy: Link1Policy
    options: str
    grid: SweepGrid
    cells: dict[Cell, dict[float, StoredTrial]]
    jam_rule: JamRule = JamRule.SNAP
    _fixed: dict = field(default_factory=dict, repr=False, compare=False)
    _ordered: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_trials(self) -> int:
        return sum(len(v) for v in self.cells.values())

    def trials_by_speed(self) -> dict[float, int]:
        """How many of the scans' trials each push speed [l/s] produced (a multi-fidelity scan holds two)."""
        return dict(sorted(Counter(t.scenario.push_speed for scan in self.cells.values() for t in scan.values())
                           .items()))

    def trial(self, cell: Cell, xc: float) -> StoredTrial | None:
        return self.cells.get(cell, {}).get(round(xc, 9))

    def matched(self, other: "Scans", ordered: bool = False) -> Iterator[tuple[Cell, float, StoredTrial, StoredTrial]]:
        """(cell, xc, this trial, other's trial) for every trial both scans hold; with ordered, the cells sorted
        and each scan from outside in, else in storage order."""
        for cell in (sorted(self.cells) if ordered else self.cells):
            mine, theirs = self.cells[cell], other.cells.get(cell, {})
            for xc in (sorted(mine, reverse=True) if ordered else mine):
                t = theirs.get(xc)
                if t is not None:
                    yield cell, xc, mine[xc], t

    def ordered(self, cell: Cell, design) -> tuple[list[tuple[float, StoredTrial]], bool]:
        """The cell's stored trials along its xc scan from outside in, up to the first missing value,
        and whether none is missing."""
        hit = self._ordered.get(cell)
        if hit is None:
            stored = self.cells.get(cell, {})
            out = []
            for xc in xc_scan(design, cell[3], self.grid.xc_step):
                t = stored.get(round(float(xc), 9))
                if t is None:
                    break
                out.append((float(xc), t))
            hit = self._ordered[cell] = (out, len(out) == len(xc_scan(design, cell[3], self.grid.xc_step)))
        return hit

    def outcome(self, t: StoredTrial, reading: ClosureReading, fingers: FingersOption):
        """(outcome, deciding finger) of a stored trial through :func:`models.combine_fingers`.

        A trial with no two-point ending on either finger has the same outcome
        under every closure reading, so it is classified once per fingers option.
        """
        two_point = Ending.TWO_POINT in (t.right.ending, t.left.ending)
        if two_point:
            return t.trial().outcome_under(reading, fingers)
        key = (t.key, fingers)
        hit = self._fixed.get(key)
        if hit is None:
            hit = self._fixed[key] = t.trial().outcome_under(reading, fingers)
        return hit


def _cell(t: StoredTrial) -> Cell:
    return (t.design.phi1_deg, t.design.phi2_deg, t.design.k_ratio, t.obj.r)


def dominant_options(store: ResultStore, backend: str) -> str | None:
    """The options text most rows of a backend share (None without rows)."""
    counts = Counter(t.options for t in store.trials(backend))
    return counts.most_common(1)[0][0] if counts else None


def cut_at_first_success(scan: dict[float, StoredTrial],
                         stop: tuple[ClosureReading, FingersOption]) -> dict[float, StoredTrial]:
    """A streamed scan (xc [l] -> trial) cut at its first success under stop: the trials from the outside in,
    down to and including the outermost xc whose trial succeeds under stop (the whole scan when none does).

    A streaming sweep keeps a few xc values of a scan in flight and stores those still running when the scan
    succeeds; which of them were stored depends on scheduling (the lookahead, where a killed sweep resumed),
    never on the scan, so they do not belong to it.
    """
    for xc in sorted(scan, reverse=True):
        t = scan[xc]
        if t.trial().outcome_under(*stop)[0] is Outcome.SUCCESS:
            return {x: v for x, v in scan.items() if x >= xc}
    return scan


def load_scans(store: ResultStore, backend: str, grid: SweepGrid, policy: Link1Policy = Link1Policy.PUSH,
               options: dict | str | None = None, trials: list[StoredTrial] | None = None,
               cut: tuple[ClosureReading, FingersOption] | None = None, whole=(),
               jam_rule: JamRule = JamRule.SNAP, push_speed: float | None = None,
               plan: EngineScan | None = None) -> Scans:
    """Group a backend's stored trials (current version, given options, grid's mu, jam rule) by cell.

    options: a dict or stored text; None takes the options most rows share.
    jam_rule: the scenario's jam rule the rows were run under (problem.md section 2, item 4); rows of the
        other rule are left out, so a scan never mixes the two.
    trials: the backend's rows if already loaded (saves reading the store again).
    cut: for a backend whose sweep streams (the engine), the (reading, fingers) whose first success ends a
        scan (the runner's ``stop``): each scan is cut there (:func:`cut_at_first_success`), so the scans are
        the same whatever the sweep's scheduling; None keeps every stored trial (scans solved whole).
    whole: cells (phi1, phi2, k_ratio, r) whose scans were run whole (``stop=None``), kept uncut.
    push_speed: only rows of this push speed [l/s] (None: every speed; a study's store holds one); with a
        multi-fidelity plan, the certified speed.
    plan: with cut, a multi-fidelity engine scan (:class:`models.EngineScan`): each scan is its plan's merge of
        the fast and the certified rows (:func:`.fidelity.merge_scan`); the whole cells are certified rows.
    """
    rows = trials if trials is not None else store.trials(backend)
    text = options if isinstance(options, str) else (options_text(options) if options is not None else None)
    if text is None:
        counts = Counter(t.options for t in rows)
        text = counts.most_common(1)[0][0] if counts else ""
    jam_rule = JamRule.parse(jam_rule)
    version = store.version_of(backend)
    multi = plan is not None and plan.multi and cut is not None
    if multi and push_speed is None:
        push_speed = Scenario().push_speed
    speeds = None if push_speed is None else {push_speed} | ({plan.fast_speed} if multi else set())
    wanted = [t for t in rows if t.options == text and t.version == version and t.scenario.mu == grid.mu
              and t.scenario.jam_rule is jam_rule and (speeds is None or t.scenario.push_speed in speeds)]
    by_speed: dict[float, dict[Cell, dict[float, StoredTrial]]] = defaultdict(lambda: defaultdict(dict))
    for t in wanted:
        if t.scenario.link1_policy is policy:
            by_speed[t.scenario.push_speed][_cell(t)][round(t.obj.xc, 9)] = t
    if policy is Link1Policy.ACTUATE:
        for t in wanted:
            if t.scenario.link1_policy is Link1Policy.PUSH and actuate_reusable(t):
                by_speed[t.scenario.push_speed][_cell(t)].setdefault(round(t.obj.xc, 9), t)
    if not multi:
        cells: dict[Cell, dict[float, StoredTrial]] = defaultdict(dict)
        for scans in by_speed.values():
            for c, scan in scans.items():
                cells[c].update(scan)
        if cut is not None:
            keep = set(whole)
            cells = {c: (scan if c in keep else cut_at_first_success(scan, cut)) for c, scan in cells.items()}
        return Scans(backend, policy, text, grid, dict(cells), jam_rule)
    fast, certified = by_speed.get(plan.fast_speed, {}), by_speed.get(push_speed, {})
    keep = set(whole)
    cells = {}
    for c in set(fast) | set(certified):
        if c in keep:
            cells[c] = dict(certified.get(c, {}))
        else:
            design = FingerDesign(c[0], c[1], c[2])
            cells[c] = merge_scan(design, c[3], grid.xc_step, fast.get(c, {}), certified.get(c, {}), plan, cut)
    return Scans(backend, policy, text, grid, {c: s for c, s in cells.items() if s}, jam_rule)


@dataclass(frozen=True)
class CellWorkspace:
    """One design's workspace under a reading.

    xc_max: largest grid xc with success [l], or None when none succeeds.
    outcome_beyond: outcome at the grid value just outside (None for an engine error there).
    xc_beyond: that grid value [l] (None when every solved value succeeds: it is then geometry-pruned).
    first_contact_beyond: the deciding finger's first contact site there.
    complete: whether the stored trials cover the scan down to the first success (or to xc = 0).
    """

    xc_max: float | None
    outcome_beyond: Outcome | None
    xc_beyond: float | None
    first_contact_beyond: ContactSite | None
    complete: bool

    @property
    def value(self) -> float:
        """xc_max with None drawn as 0 (problem.md section 5: 0 when no grid value succeeds)."""
        return 0.0 if self.xc_max is None else self.xc_max


@dataclass(frozen=True)
class Workspace:
    """Every cell's workspace for one backend under one reading."""

    backend: str
    policy: Link1Policy
    reading: ClosureReading
    fingers: FingersOption
    grid: SweepGrid
    cells: dict[Cell, CellWorkspace]
    jam_rule: JamRule = JamRule.SNAP

    def label(self) -> str:
        return (f"{self.backend}, closure={self.reading.name}, link1_policy={self.policy.value}, "
                f"fingers={self.fingers.value}, jam_rule={self.jam_rule.value}")

    def panel(self, k_ratio: float, r: float) -> dict[tuple[float, float], CellWorkspace]:
        """(phi1, phi2) -> workspace for one panel of Figure 4."""
        return {(c[0], c[1]): w for c, w in self.cells.items() if c[2] == k_ratio and c[3] == r}

    def panel_array(self, k_ratio: float, r: float) -> tuple[np.ndarray, np.ndarray]:
        """The panel as an (n, n) array over (phi1 rows, phi2 columns) [l], NaN where invalid or missing,
        with the grid's angles [deg] of shape (n,)."""
        angles = np.arange(0.0, 90.0 + 1e-9, self.grid.phi_step_deg)
        out = np.full((len(angles), len(angles)), np.nan)
        for (p1, p2), w in self.panel(k_ratio, r).items():
            if w.complete:
                out[int(round(p1 / self.grid.phi_step_deg)), int(round(p2 / self.grid.phi_step_deg))] = w.value
        return out, angles

    def maximum(self, k_ratio: float, r: float) -> tuple[float, list[tuple[float, float]]]:
        """The panel's largest (xc)max [l] and the designs (phi1, phi2) [deg] that reach it."""
        cells = {d: w.value for d, w in self.panel(k_ratio, r).items() if w.complete}
        if not cells:
            return math.nan, []
        best = max(cells.values())
        return best, sorted(d for d, v in cells.items() if v >= best - 1e-9)


def workspace(scans: Scans, reading: ClosureReading = ClosureReading(None),
              fingers: FingersOption = FingersOption.INDEPENDENT, only=None) -> Workspace:
    """Classify every scan under a reading and reduce it to (xc)max and the outcome just outside.

    only: the cells (phi1, phi2, k_ratio, r) to compute, or None for the whole grid.
    """
    out: dict[Cell, CellWorkspace] = {}
    grid = scans.grid
    wanted = None if only is None else set(only)
    for k in grid.k_ratios:
        for r in grid.radii:
            for design in (d for d in grid.designs() if d.k_ratio == k):
                cell = (design.phi1_deg, design.phi2_deg, k, r)
                if wanted is not None and cell not in wanted:
                    continue
                ordered, full = scans.ordered(cell, design)
                xcs, outcomes, deciders = [], [], []
                complete = full
                for xc, t in ordered:
                    outcome, finger = scans.outcome(t, reading, fingers)
                    xcs.append(xc)
                    outcomes.append(outcome)
                    deciders.append((t.right if finger.value == "right" else t.left).first_contact)
                    if outcome is Outcome.SUCCESS:
                        complete = True
                        break
                scan = xc_max_from(xcs, outcomes, grid.xc_step)
                i = len(scan.xcs) - (2 if scan.xc_max is not None else 1)
                beyond_xc = xcs[i] if 0 <= i < len(xcs) else None
                out[cell] = CellWorkspace(scan.xc_max, scan.outcome_beyond, beyond_xc,
                                          deciders[i] if beyond_xc is not None else None, complete)
    return Workspace(scans.backend, scans.policy, reading, fingers, grid, out, scans.jam_rule)
