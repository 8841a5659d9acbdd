"""Sweep orchestration: run a design grid on a backend, skipping what the store holds.

A *cell* is one xc scan: a design (phi1, phi2, k1/k2), an object radius and a
scenario. Its xc values come from :func:`models.xc_scan` (outside in, pruned by
geometry). A backend runner either takes whole scans at once (the analytic
solver: every xc of every cell is solved, so every reading can be applied
later), or streams (the engine): each cell keeps a few xc values in flight on
one queue that the backend reads while it runs, the next xc of a cell joining
as one of its trials fails, and the cell stops at its first success under the
runner's ``stop`` reading, as the paper's scan does (the trials still in flight
then finish; only those the scan reads are stored, see :mod:`.read_set`). Every weaker reading succeeds there too, so
the stored trials give the ``(xc)max`` of the stop reading and of every weaker
one, and the outcome just outside it; stricter readings need whole scans (``stop=None``), which
:func:`run_sweep` can run for chosen cells only.

With ``link1_policy=actuate`` only trials whose first contact is on link 1 push
differently (problem.md section 2, item 3); a stored ``push`` trial of the same
backend and options without a link-1 first contact *is* the ``actuate`` trial,
and is used instead of solving again (:func:`actuate_reusable`).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field

from compliant_grasp.analysis.store import ResultStore, StoredTrial
from compliant_grasp.models import (
    ClosureReading, EngineScan, FingerDesign, FingersOption, GraspObject, Link1Policy, Outcome, Scenario, Status,
    SweepGrid, TrialQueue, TrialResult, actuate_reusable, replay, xc_scan,
)
from compliant_grasp.models.queue import Ticket
from compliant_grasp.models.scan_plan import MISSING

from .pool import Unfinished
from .progress import Progress
from .read_set import ReadSet
from .runners import Runner, lookahead


def outcome_under(trial: StoredTrial | TrialResult, stop: tuple[ClosureReading, FingersOption]) -> Outcome | None:
    """The outcome under a (reading, fingers) pair (None for an engine error); judging it never needs the path."""
    t = trial.trial() if isinstance(trial, StoredTrial) else trial
    return t.outcome_under(*stop)[0]


def succeeds(trial: StoredTrial | TrialResult, stop: tuple[ClosureReading, FingersOption]) -> bool:
    """Success under a (reading, fingers) pair."""
    return outcome_under(trial, stop) is Outcome.SUCCESS


@dataclass
class SweepSummary:
    """What one sweep (backend, link-1 policy) did."""

    backend: str
    link1_policy: str
    cells: int
    trials_run: int = 0
    skipped_stored: int = 0
    reused_push: int = 0
    certified_run: int = 0
    errors: int = 0
    stored_errors: int = 0
    wall_s: float = 0.0
    substeps: int = 0
    batch_full: float | None = None
    error_messages: list[str] = field(default_factory=list)
    note: str = ""

    def line(self) -> str:
        note = f", {self.note}" if self.note else ""
        certified = f" ({self.certified_run} at the certified speed)" if self.certified_run else ""
        return (f"{self.backend} ({self.link1_policy}{note}): {self.cells} scans, {self.trials_run} trials run{certified}, "
                f"{self.skipped_stored} skipped as stored, {self.reused_push} reused from push, "
                f"{self.errors} errors{self._stored_errors()}, wall time {self.wall_s:.1f} s{self._engine_work()}")

    def _stored_errors(self) -> str:
        return f" (and {self.stored_errors} trial errors stored earlier)" if self.stored_errors else ""

    @property
    def failed(self) -> bool:
        """Whether this sweep's trials, in the store now, include errors (run now or earlier)."""
        return bool(self.errors or self.stored_errors)

    def _engine_work(self) -> str:
        if not self.substeps:
            return ""
        return f", {self.substeps:.3g} substeps, batch {self.batch_full:.0%} full"

    def to_json(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "error_messages"} | {
            "first_errors": self.error_messages[:5]}


def cells(grid: SweepGrid) -> list[tuple[FingerDesign, float]]:
    """The grid's scans: every design at every radius."""
    return [(d, r) for r in grid.radii for d in grid.designs()]


@dataclass
class _Scan:
    """One cell's xc scan as the sweep walks it, outside in.

    xcs: the xc values to visit [l]; pos: how many of them were visited;
    flying: trials of this scan queued and not yet finished; finished: it
    found its first success (a streaming scan stops there; a multi-fidelity
    scan's fast pass), or it has no fast pass (a scan the plan walks at the
    certified speed); streams: it walks values the lookahead keeps in flight
    (its first pass, or a walk at the certified speed), so it counts towards
    the lookahead; walks: its plan walks it at the certified speed now.
    Multi-fidelity only: fast, certified: index -> outcome under the stop
    reading (None: an engine error) of the values known at each speed;
    probed: certified values looked up in the store or queued; planned: the
    plan asks for nothing more; ahead: certified values a walk queued ahead of
    its plan's rounds, which no round has asked for yet. Streaming only:
    queued: the tickets of the trials in flight, by (value, push speed); reads: the finished trials held
    until the scan reads them (:mod:`.read_set`).
    """

    design: FingerDesign
    r: float
    xcs: list[float]
    pos: int = 0
    flying: int = 0
    finished: bool = False
    streams: bool = True
    walks: bool = False
    fast: dict[int, Outcome | None] = field(default_factory=dict)
    certified: dict[int, Outcome | None] = field(default_factory=dict)
    probed: set[int] = field(default_factory=set)
    planned: bool = False
    queued: dict[tuple[int, float], Ticket] = field(default_factory=dict)
    ahead: set[int] = field(default_factory=set)
    reads: ReadSet = field(default_factory=ReadSet)

    def streaming(self, multi: bool) -> bool:
        first_pass = not self.finished and self.pos < len(self.xcs)
        if multi:
            return first_pass or self.walks
        return first_pass or (not self.finished and self.flying > 0)


class _Sweep:
    """The state of one :func:`run_sweep`: what the store held, each scan's progress, the queue."""

    def __init__(self, grid: SweepGrid, runner: Runner, store: ResultStore, scenario: Scenario, only, xcs,
                 progress_stream, every_s: float, note: str, plan: EngineScan | None = None):
        self.runner, self.store, self.scenario = runner, store, scenario
        self.plan = plan if plan is not None and plan.multi and runner.streaming else None
        # the scenario of the scan's first pass: the fast speed in a multi-fidelity scan
        self.first = scenario.replace(push_speed=self.plan.fast_speed) if self.plan else scenario
        self.policy = scenario.link1_policy
        wanted = None if only is None else set(only)
        self.scans = [_Scan(d, r, [float(x) for x in (xc_scan(d, r, grid.xc_step) if xcs is None else xcs(d, r))])
                      for d, r in cells(grid) if wanted is None or (d.phi1_deg, d.phi2_deg, d.k_ratio, r) in wanted]
        if self.plan is not None:
            for scan in self.scans:  # a design the plan walks at the certified speed has no fast pass
                scan.finished = not self.plan.scans_fast(scan.design)
        self.summary = SweepSummary(runner.name, self.policy.value, len(self.scans), note=note)
        # what the store held when the sweep began (without paths); trials run now are not kept in memory
        self.stored: dict[str, StoredTrial] = {s.key: s for s in store.trials(runner.name)}
        # a multi-fidelity scan's certified values join the total as its plan asks for them
        self.progress = Progress(f"{runner.name} ({self.policy.value})",
                                 sum(len(s.xcs) for s in self.scans if not s.finished), progress_stream, every_s)
        self.queue = TrialQueue()
        self.owner: dict[str, tuple[int, int]] = {}  # streaming only: (scan, value) of each queued trial
        self.running = len(self.scans)  # scans that stream, for the lookahead
        self.kept: list[TrialResult] = []  # streaming only: finished trials the scans read, to store

    def key(self, design: FingerDesign, obj: GraspObject, scenario: Scenario) -> str:
        return self.store.key(self.runner.name, design, obj, scenario, self.runner.options)

    def known(self, design: FingerDesign, obj: GraspObject, scenario: Scenario) -> tuple[StoredTrial | None, bool]:
        """The stored trial (or the reusable push trial, flagged True), or None."""
        hit = self.stored.get(self.key(design, obj, scenario))
        if hit is not None or self.policy is Link1Policy.PUSH:
            return hit, False
        push = self.stored.get(self.key(design, obj, scenario.replace(link1_policy=Link1Policy.PUSH)))
        if push is not None and actuate_reusable(push):
            return push, True
        return None, False

    def _skipped(self, hit: StoredTrial, reused: bool) -> None:
        t = hit.trial()
        if t.status is Status.ERROR:
            self.summary.stored_errors += 1
            self.summary.error_messages.append(f"{t.design} {t.obj}: {t.message} (stored earlier)")
        if reused:
            self.summary.reused_push += 1
        else:
            self.summary.skipped_stored += 1
        self.progress.advance(1)

    def _queue(self, i: int, j: int, scenario: Scenario) -> None:
        scan = self.scans[i]
        obj = GraspObject(scan.r, scan.xcs[j])
        ticket = self.queue.put((scan.design, obj, scenario))
        if self.runner.streaming:
            self.owner[self.key(scan.design, obj, scenario)] = (i, j)
            scan.queued[j, scenario.push_speed] = ticket
        scan.flying += 1

    def _withdraw_inward(self, i: int, f: int, scenario: Scenario) -> None:
        """Scan i succeeded at value f under this scenario: withdraw the trials inward of f that no scan reads
        and that still wait. A first pass (fast, or the single-speed scan) is read from the outside in to its
        first success only. At the certified speed of a multi-fidelity scan only values a walk queued ahead
        of its plan's rounds go, and only those a chunk or more inward of the success: every value of a round
        runs (:func:`models.replay`), and a walk's round starts at its first unknown value, so at or outside
        the success."""
        scan = self.scans[i]
        first_pass = scenario == self.first
        for (j, speed), ticket in list(scan.queued.items()):
            if speed != scenario.push_speed or j <= f:
                continue
            if not first_pass and (j not in scan.ahead or j < f + self.plan.chunk):
                continue
            if self.queue.withdraw(ticket):
                del scan.queued[j, speed]
                scan.flying -= 1
                self.owner.pop(self.key(*ticket.spec))
                if not first_pass:
                    scan.ahead.discard(j)
                    scan.probed.discard(j)  # looked up again should a round ever ask for it
                    self.progress.total -= 1  # a certified value joined the total when it was queued

    def fill(self, i: int) -> None:
        """Queue scan i's next xc values (up to its share in flight), skipping what the store holds; in a
        multi-fidelity scan, then queue what its plan asks for at the certified speed."""
        scan, streaming = self.scans[i], self.runner.streaming
        ahead = lookahead(self.runner, self.running) if streaming else None
        while not scan.finished and scan.pos < len(scan.xcs) and (ahead is None or scan.flying < ahead):
            j = scan.pos
            scan.pos += 1
            hit, reused = self.known(scan.design, GraspObject(scan.r, scan.xcs[j]), self.first)
            if hit is None:
                self._queue(i, j, self.first)
                continue
            self._skipped(hit, reused)
            outcome = outcome_under(hit, self.runner.stop) if streaming else None
            if streaming:
                self.kept += scan.reads.first_pass(j, outcome)
            if self.plan is not None:
                scan.fast[j] = outcome
            if outcome is Outcome.SUCCESS:
                scan.finished = True
        if self.plan is not None and not scan.planned and (scan.finished or scan.pos >= len(scan.xcs)):
            self._certify(i)  # the fast pass has queued its last value: the plan may ask for more
        streams = scan.streaming(self.plan is not None)
        if streams != scan.streams:
            scan.streams = streams
            self.running += 1 if streams else -1

    def _certified(self, i: int, j: int):
        """Scan i's value j at the certified speed: its outcome, looked up in the store once, or MISSING."""
        scan = self.scans[i]
        if j in scan.certified:
            return scan.certified[j]
        if j in scan.probed:
            return MISSING  # queued
        scan.probed.add(j)
        hit, reused = self.known(scan.design, GraspObject(scan.r, scan.xcs[j]), self.scenario)
        if hit is None:
            return MISSING
        self._skipped(hit, reused)
        label = scan.certified[j] = outcome_under(hit, self.runner.stop)
        return label

    def _certify(self, i: int) -> None:
        """Replay scan i's plan (:func:`models.replay`); queue the certified values it lacks."""
        scan = self.scans[i]
        queued = set(scan.probed) - set(scan.certified)
        state = replay(len(scan.xcs), lambda j: scan.fast.get(j, MISSING), lambda j: self._plan_reads(i, j),
                       self.plan, scan.design)
        if state.fast_missing is not None:
            return
        for j in state.missing:
            scan.ahead.discard(j)  # asked for by a round now
            if j not in queued:
                self.progress.total += 1
                self._queue(i, j, self.scenario)
        if state.walking and state.missing and Outcome.SUCCESS not in scan.certified.values():
            self._walk_ahead(i, max(state.missing) + 1)  # a walk with a known success ends there
        scan.planned = state.done
        scan.walks = state.walking and not state.done
        if state.done:
            scan.reads.plan_done()

    def _plan_reads(self, i: int, j: int):
        """The plan of scan i reads its certified value j: stored once finished (:mod:`.read_set`)."""
        self.kept += self.scans[i].reads.plan_read(j)
        return self._certified(i, j)

    def _walk_ahead(self, i: int, j: int) -> None:
        """A scan walked at the certified speed keeps as many values in flight as a single-speed scan does
        (:func:`.runners.lookahead`), from value j inward: its next rounds' requests, queued early (those past
        its first success run and are stored, as a single-speed scan's are, and are not part of the scan)."""
        scan = self.scans[i]
        ahead = lookahead(self.runner, self.running)
        while j < len(scan.xcs) and scan.flying < ahead:
            if j not in scan.probed:
                label = self._certified(i, j)
                if label is Outcome.SUCCESS:
                    return  # stored: the walk ends here
                if label == MISSING:
                    self.progress.total += 1
                    self._queue(i, j, self.scenario)
                    scan.ahead.add(j)
            j += 1

    def finished(self, t: TrialResult) -> None:
        """A streaming trial has ended: its scan may stop, or queue its next xc."""
        owner = self.owner.pop(self.key(t.design, t.obj, t.scenario), None)
        if owner is None:
            self.kept.append(t)
            return
        i, j = owner
        scan = self.scans[i]
        scan.flying -= 1
        del scan.queued[j, t.scenario.push_speed]
        fast_pass = t.scenario == self.first
        outcome = outcome_under(t, self.runner.stop)
        if outcome is Outcome.SUCCESS:
            self._withdraw_inward(i, j, t.scenario)
        if fast_pass:
            self.kept += scan.reads.first_pass(j, outcome, t)
        if self.plan is not None:
            if fast_pass:
                scan.fast[j] = outcome
            if t.scenario == self.scenario:
                scan.certified[j] = outcome
                self.summary.certified_run += 1
                self.kept += scan.reads.certified_done(j, t, asked=False)
        scan.finished = scan.finished or (fast_pass and outcome is Outcome.SUCCESS)
        self.fill(i)

    def results(self) -> Iterator[list[TrialResult | Unfinished]]:
        """The runner's result groups until the queue stays empty (a lazy backend drains it in one run)."""
        while len(self.queue):
            yield from self.runner.run(self.queue if self.runner.streaming else list(self.queue))


def run_sweep(grid: SweepGrid, runner: Runner, store: ResultStore, scenario: Scenario | None = None,
              stream=None, every_s: float = 10.0, commit_s: float = 0.2, only=None, xcs=None,
              note: str = "", plan: EngineScan | None = None) -> SweepSummary:
    """Run every trial of the grid the store lacks; commit finished results at least every commit_s seconds.

    A kill loses at most the trials in flight, those finished in the last
    commit_s seconds (one transaction per commit keeps a 300k-trial sweep from
    spending its time in commits) and, in a streaming sweep, those held until
    their scan reads them (:mod:`.read_set`: the store holds what the scans
    read, whatever the timing); a Ctrl-C commits what finished first.

    grid: the designs, radii and xc step; its mu overrides the scenario's.
    scenario: push speed, travel limit, link-1 policy and jam rule (default: the paper's).
    stream: where progress goes (default stderr).
    only: (phi1, phi2, k_ratio, r) cells to run, or None for every cell of the grid.
    note: what this sweep is, for its summary line (e.g. which cells).
    xcs: a function (design, r) -> the xc values to scan (descending, a subset of
        ``xc_scan``'s), or None for the whole scan (the sensitivity study's window).
    plan: for a streaming runner, the engine scan (:class:`models.EngineScan`); a multi-fidelity plan runs
        each scan first at its fast speed, then at the scenario's speed where :func:`models.replay` asks.
    """
    t0 = time.monotonic()
    sweep = _Sweep(grid, runner, store, (scenario or Scenario()).replace(mu=grid.mu), only, xcs, stream, every_s,
                   note, plan)
    summary = sweep.summary
    before = dict(runner.stats or {})
    for i in range(len(sweep.scans)):
        sweep.fill(i)
    pending: list[TrialResult] = []
    last, done = time.monotonic(), 0
    try:
        for results in sweep.results():
            for t in results:
                summary.trials_run += 1
                if isinstance(t, Unfinished):
                    summary.errors += 1
                    design, obj, _ = t.item
                    summary.error_messages.append(f"{design} {obj}: {t.message}")
                    continue
                done += 1
                if runner.streaming:
                    sweep.finished(t)
                else:
                    sweep.kept.append(t)
            for t in sweep.kept:  # what the scans read: stored, and its errors counted
                if t.status is Status.ERROR:
                    summary.errors += 1
                    summary.error_messages.append(f"{t.design} {t.obj}: {t.message}")
            pending += sweep.kept
            sweep.kept = []
            if time.monotonic() - last >= commit_s:
                store.put(pending, runner.options)
                sweep.progress.advance(done)
                pending, last, done = [], time.monotonic(), 0
    except KeyboardInterrupt:
        store.put(pending, runner.options)  # what finished is kept: a rerun resumes after it
        raise
    store.put(pending, runner.options)
    sweep.progress.advance(done)
    sweep.progress.finish()
    summary.wall_s = time.monotonic() - t0
    if runner.stats is not None and runner.stats.get("capacity", 0) > before.get("capacity", 0):
        summary.substeps = runner.stats["steps"] - before.get("steps", 0)
        summary.batch_full = summary.substeps / (runner.stats["capacity"] - before.get("capacity", 0))
    return summary
