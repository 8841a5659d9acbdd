"""The grasp study (problem.md section 8): close and hold at the end of every touching push, and scan the held
workspace from the outside in.

For each cell of a grid (design, radius) and each stored stopping rule (``push_end``, read by the
``two_point`` and ``push_end`` views, and the push-on rule ``deflection_limit``), the xc scan of
:func:`models.xc_scan` is walked from the outside in, ``chunk`` values of every
open scan at a time on one engine batch. Every value gets a grasp test where its
push touches a finger (the runner decides: an untouched push is stored untested).
A scan closes when every criterion has found its first held value, or at the
scan's end; the values run past a criterion's first held value are stored but
never read by it (:func:`evaluation.held.scan_cell`), so the held workspaces are
a function of the grasp tests alone: a killed and resumed study, or a store that
holds more tests, gives the same workspaces. Every test is committed as its group
finishes (:class:`store.grasp_table.GraspTable`).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field, replace

from compliant_grasp.analysis.evaluation.held import STORED_RULE, HeldCriterion, criteria, views_of
from compliant_grasp.analysis.runs.grasp_runner import GraspRunner
from compliant_grasp.analysis.runs.progress import Progress
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspRow, GraspTable
from compliant_grasp.models import FingerDesign, GraspObject, ParameterError, Scenario, SweepGrid, grid_label, xc_scan

CHUNK = 4  # values of each open scan per round: a scan of the quick grid reaches its first held value in a few


@dataclass
class GraspStudySummary:
    """What one grasp study did: scans, tests run (grasp tested or not), skipped as stored, errors, times."""

    grid: str
    stop_rules: tuple[str, ...]
    scans: int
    trials_run: int = 0
    grasp_tested: int = 0
    skipped_stored: int = 0
    errors: int = 0
    wall_s: float = 0.0
    test_wall_s: float = 0.0
    error_messages: list[str] = field(default_factory=list)

    @property
    def s_per_test(self) -> float | None:
        return self.test_wall_s / self.grasp_tested if self.grasp_tested else None

    def line(self) -> str:
        per = f", {self.s_per_test:.2f} engine s per grasp-tested trial" if self.s_per_test else ""
        return (f"grasp study ({', '.join(self.stop_rules)}): {self.scans} scans, {self.trials_run} pushes run "
                f"({self.grasp_tested} grasp-tested), {self.skipped_stored} skipped as stored, {self.errors} errors, "
                f"wall time {self.wall_s:.1f} s{per}")

    def to_json(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "error_messages"} | {
            "s_per_test": self.s_per_test, "first_errors": self.error_messages[:5]}


@dataclass
class _Scan:
    design: FingerDesign
    r: float
    stop_rule: str
    xcs: list[float]
    pos: int = 0
    flying: int = 0
    held: set[str] = field(default_factory=set)

    def open(self, wanted: int) -> bool:
        return len(self.held) < wanted and self.pos < len(self.xcs)


def check_stop_rules(rules, simulated=(STORED_RULE,)) -> tuple[str, ...]:
    """The stored stopping rules as a tuple, or a ParameterError naming the first one not valid (or not simulated)."""
    rules = tuple(rules)
    valid = [r for r in simulated]
    bad = [r for r in rules if r not in valid]
    if not rules or bad:
        raise ParameterError(f"stop rule {bad[0] if bad else '(none)'!r} is not valid; choose one or more of: "
                             f"{', '.join(valid)}")
    return rules


def run_grasp_study(grid: SweepGrid, store: ResultStore, runner: GraspRunner, stop_rules=None,
                    scenario: Scenario | None = None, held: tuple[HeldCriterion, ...] | None = None,
                    chunk: int = CHUNK, stream=None, every_s: float = 10.0, only=None) -> GraspStudySummary:
    """Run the grasp scans the store lacks; returns the summary (its line is also printed to stream).

    grid: the designs, radii and xc step; its mu overrides the scenario's.
    runner: the engine's grasp tests (:func:`runs.grasp_runner.engine_grasp_runner`).
    held: the criteria whose first held value ends a scan (default: form, force and every strength level).
    only: (phi1, phi2, k_ratio, r) cells to run, or None for every cell.
    """
    stop_rules = check_stop_rules(runner.stop_rules if stop_rules is None else stop_rules, runner.stop_rules)
    if not (isinstance(chunk, int) and 1 <= chunk <= 1000):
        raise ParameterError(f"chunk={chunk!r} is out of range; valid: an integer 1 <= chunk <= 1000")
    t0 = time.monotonic()
    stream = stream if stream is not None else sys.stderr
    scenario = (scenario or Scenario()).replace(mu=grid.mu)
    held = held if held is not None else criteria()
    table = GraspTable(store)
    wanted = None if only is None else set(only)
    scans = [_Scan(d, r, rule, [float(x) for x in xc_scan(d, r, grid.xc_step)])
             for rule in stop_rules for r in grid.radii for d in grid.designs()
             if wanted is None or (d.phi1_deg, d.phi2_deg, d.k_ratio, r) in wanted]
    summary = GraspStudySummary(grid_label(grid), stop_rules, len(scans))
    stored = {g.key: g for rule in stop_rules for g in table.rows(
        stop_rule=rule, engine_options=runner.engine_options, grasp_options=runner.grasp_options,
        version=runner.version_of(rule))}
    progress = Progress("grasp study", sum(len(s.xcs) for s in scans), stream, every_s)

    def key(scan: _Scan, xc: float) -> str:
        return table.key(scan.design, GraspObject(scan.r, xc), scenario, scan.stop_rule, runner.engine_options,
                         runner.grasp_options, runner.version_of(scan.stop_rule))

    def note(scan: _Scan, g: GraspRow) -> None:  # a criterion is found once it holds under every view of the rule
        scan.held |= {c.name for c in held if all(c.holds(g, view) for view in views_of(scan.stop_rule))}

    while True:
        batch: list[tuple[int, float]] = []
        for i, scan in enumerate(scans):
            taken = 0
            while scan.open(len(held)) and taken < chunk:
                xc = scan.xcs[scan.pos]
                scan.pos += 1
                hit = stored.get(key(scan, xc))
                if hit is not None:
                    summary.skipped_stored += 1
                    progress.advance(1)
                    note(scan, hit)
                    continue
                batch.append((i, xc))
                taken += 1
        if not batch:
            break
        owner = {key(scans[i], xc): i for i, xc in batch}
        keys = {(scans[i].design, scans[i].r, scans[i].stop_rule, xc): k for k, (i, xc) in zip(owner, batch)}
        specs = [((scans[i].design, GraspObject(scans[i].r, xc), scenario), scans[i].stop_rule) for i, xc in batch]
        for group in runner.run(specs):
            rows = []
            for g in group:
                k = keys.get((g.design, g.obj.r, g.stop_rule, g.obj.xc)) or key(
                    _Scan(g.design, g.obj.r, g.stop_rule, []), g.obj.xc)
                rows.append(_keyed(g, k, runner))
                summary.trials_run += 1
                summary.grasp_tested += g.tested
                summary.test_wall_s += g.wall_s if g.tested else 0.0
                if not g.ok or g.push_outcome is None:
                    summary.errors += 1
                    summary.error_messages.append(f"{g.design} {g.obj} stop={g.stop_rule}: {g.message}")
                i = owner.get(k)
                if i is not None:
                    note(scans[i], rows[-1])
            table.put(rows, runner.engine_options, runner.grasp_options)
            progress.advance(len(rows))
    progress.total = max(progress.done, 1)
    progress.finish()
    summary.wall_s = time.monotonic() - t0
    stream.write(summary.line() + "\n")
    return summary



def _keyed(g: GraspRow, key: str, runner: GraspRunner) -> GraspRow:
    return replace(g, key=key, version=runner.version_of(g.stop_rule), trial_key=runner.trial_key(g.design, g.obj, g.scenario))
