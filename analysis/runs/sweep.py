"""Sweep orchestration: run a design grid on a backend, skipping what the store holds.

A *cell* is one xc scan: a design (phi1, phi2, k1/k2), an object radius and a
scenario. Its xc values come from :func:`models.xc_scan` (outside in, pruned by
geometry). A backend runner either takes whole scans at once (the analytic
solver: every xc of every cell is solved, so every reading can be applied
later), or streams (the engine): the backend reads one queue while it runs,
and each scan is reconciled with its plan (:func:`models.replay`) whenever one
of its trials ends. The plan says which trials the scan needs now and which are
worth running speculatively (a walk's next values, up to the scan's share of
the trials in flight, :func:`.runners.lookahead`); the sweep queues what is
wanted and not queued and withdraws what is queued, still waiting and no longer
wanted. A single-speed scan is a walk from the outside in to its first success
under the runner's ``stop`` reading, as the paper's scan does. Every weaker
reading succeeds there too, so the stored trials give the ``(xc)max`` of the
stop reading and of every weaker one, and the outcome just outside it;
stricter readings need whole scans (``stop=None``), which :func:`run_sweep`
can run for chosen cells only.

A finished trial is held until the plan's rounds read it
(:attr:`models.Replay.read`, never a speculative look) and stored then; one
the plan never reads is dropped when the scan is done. Since what a scan wants
and reads is a function of the outcomes known, the scans a sweep makes up and
the trials it stores do not depend on the order its trials end in, nor on
where a killed sweep resumed.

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
    ClosureReading, EngineScan, FingerDesign, FingersOption, GraspObject, Link1Policy, Outcome, ParameterError,
    Scenario, Status,
    SweepGrid, TrialQueue, TrialResult, actuate_reusable, replay, xc_scan,
)
from compliant_grasp.models.queue import Ticket
from compliant_grasp.models.scan_plan import CERTIFIED, FAST, MISSING, Trial

from .pool import Unfinished
from .progress import Progress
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
    rate_vs_raw: float | None = None  # substeps per second against raw Batch.step on a full batch, where measured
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
        rate = "" if self.rate_vs_raw is None else f", {self.rate_vs_raw:.2f} of raw Batch.step"
        return f", {self.substeps:.3g} substeps, batch {self.batch_full:.0%} full{rate}"

    def rate_line(self) -> str:
        """The engine pass's stepping rate against raw Batch.step (once measured), on a line of its own."""
        note = f", {self.note}" if self.note else ""
        return (f"{self.backend} ({self.link1_policy}{note}): {self.substeps / self.wall_s:.4g} substeps/s, "
                f"{self.rate_vs_raw:.2f} of raw Batch.step")

    def to_json(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "error_messages"} | {
            "first_errors": self.error_messages[:5]}


def cells(grid: SweepGrid) -> list[tuple[FingerDesign, float]]:
    """The grid's scans: every design at every radius."""
    return [(d, r) for r in grid.radii for d in grid.designs()]


@dataclass
class _Scan:
    """One cell's xc scan and what the sweep knows of its trials.

    xcs: the xc values, outside in [l]. Trials are named (index, speed) as :func:`models.replay` names them
    (speed FAST or CERTIFIED). known: outcome under the stop reading (None: an engine error) of each trial
    stored or finished; absent: trials looked up in the store and not there; queued: the tickets of the
    trials queued and not finished (waiting or running); held: trials finished now that the plan's rounds
    have not read yet (stored once read, dropped if the scan is done without them); walking: its plan walks
    now, so it counts towards the lookahead.
    """

    design: FingerDesign
    r: float
    xcs: list[float]
    known: dict[Trial, Outcome | None] = field(default_factory=dict)
    absent: set[Trial] = field(default_factory=set)
    queued: dict[Trial, Ticket] = field(default_factory=dict)
    held: dict[Trial, TrialResult] = field(default_factory=dict)
    walking: bool = True


class _Sweep:
    """The state of one :func:`run_sweep`: what the store held, each scan's trials, the queue.

    A streaming runner's scans are reconciled with their plan (:func:`models.replay`) whenever one of their
    trials ends: the sweep queues the trials the plan wants and that are not queued, and withdraws those
    queued, still waiting and no longer wanted. A runner that takes whole scans gets every value queued.
    """

    def __init__(self, grid: SweepGrid, runner: Runner, store: ResultStore, scenario: Scenario, only, xcs,
                 progress_stream, every_s: float, note: str, plan: EngineScan | None = None):
        self.runner, self.store, self.scenario = runner, store, scenario
        self.plan = plan if plan is not None and runner.streaming else EngineScan()
        self.scenarios = {CERTIFIED: scenario, FAST: scenario.replace(push_speed=self.plan.fast_speed)}
        self.policy = scenario.link1_policy
        wanted = None if only is None else set(only)
        self.scans = [_Scan(d, r, [float(x) for x in (xc_scan(d, r, grid.xc_step) if xcs is None else xcs(d, r))])
                      for d, r in cells(grid) if wanted is None or (d.phi1_deg, d.phi2_deg, d.k_ratio, r) in wanted]
        self.summary = SweepSummary(runner.name, self.policy.value, len(self.scans), note=note)
        # what the store held when the sweep began (without paths); trials run now are not kept in memory
        self.stored: dict[str, StoredTrial] = {s.key: s for s in store.trials(runner.name)}
        # every value once (a first pass); a multi-fidelity scan's certified trials join as they are wanted
        first = [s for s in self.scans if not self.plan.multi or self.plan.scans_fast(s.design)]
        self.progress = Progress(f"{runner.name} ({self.policy.value})", sum(len(s.xcs) for s in first),
                                 progress_stream, every_s)
        self.queue = TrialQueue()
        self.owner: dict[str, tuple[int, Trial]] = {}  # streaming only: (scan, trial) of each queued trial
        self.walking = len(self.scans)  # scans that walk, for the lookahead
        self.kept: list[TrialResult] = []  # finished trials to store: those the scans read

    def key(self, design: FingerDesign, obj: GraspObject, scenario: Scenario) -> str:
        return self.store.key(self.runner.name, design, obj, scenario, self.runner.options)

    def known(self, design: FingerDesign, obj: GraspObject, scenario: Scenario) -> tuple[StoredTrial | None, bool]:
        """The stored trial (or the reusable push trial, flagged True), or None (at once where the store held
        none of this backend's trials: a sweep from an empty store keys each trial once, as it stores it)."""
        if not self.stored:
            return None, False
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

    def _joins_total(self, speed: str) -> bool:
        """Whether a trial at this speed joins the progress total as it is wanted (a multi-fidelity scan's
        certified trials; the first pass's are counted from the start)."""
        return self.plan.multi and speed == CERTIFIED

    def queue_whole(self, i: int) -> None:
        """Queue every value of scan i the store lacks (a runner that takes whole scans)."""
        scan = self.scans[i]
        for xc in scan.xcs:
            obj = GraspObject(scan.r, xc)
            hit, reused = self.known(scan.design, obj, self.scenario)
            if hit is None:
                self.queue.put((scan.design, obj, self.scenario))
            else:
                self._skipped(hit, reused)

    def _outcome(self, i: int, trial: Trial):
        """A trial's outcome under the stop reading, from what the sweep knows or the store holds, or MISSING."""
        scan = self.scans[i]
        if trial in scan.known:
            return scan.known[trial]
        if trial in scan.queued or trial in scan.absent:
            return MISSING
        j, speed = trial
        hit, reused = self.known(scan.design, GraspObject(scan.r, scan.xcs[j]), self.scenarios[speed])
        if hit is None:
            scan.absent.add(trial)
            return MISSING
        if self._joins_total(speed):
            self.progress.total += 1
        self._skipped(hit, reused)
        label = scan.known[trial] = outcome_under(hit, self.runner.stop)
        return label

    def reconcile(self, i: int) -> None:
        """Queue the trials scan i's plan wants and that are not queued; withdraw those it no longer wants;
        keep the held trials its rounds read, and drop the rest once it is done."""
        scan = self.scans[i]
        state = replay(len(scan.xcs), lambda j: self._outcome(i, (j, FAST)), lambda j: self._outcome(i, (j, CERTIFIED)),
                       self.plan, scan.design, lookahead(self.runner, self.walking))
        for trial in state.read:
            if trial in scan.held:
                self.kept.append(scan.held.pop(trial))
        if state.done:
            scan.held.clear()  # finished, never read by the plan: not part of the scan
        wanted = state.wanted
        for trial in wanted:
            if trial not in scan.queued:
                self._queue(i, trial)
        if len(scan.queued) > len(wanted):
            keep = set(wanted)
            for trial, ticket in list(scan.queued.items()):
                if trial not in keep and self.queue.withdraw(ticket):
                    self._forget(i, trial, ticket)
        if state.walking != scan.walking:
            scan.walking = state.walking
            self.walking += 1 if state.walking else -1

    def _queue(self, i: int, trial: Trial) -> None:
        scan = self.scans[i]
        j, speed = trial
        spec = (scan.design, GraspObject(scan.r, scan.xcs[j]), self.scenarios[speed])
        scan.queued[trial] = self.queue.put(spec)
        self.owner[self.key(*spec)] = (i, trial)
        if self._joins_total(speed):
            self.progress.total += 1

    def _forget(self, i: int, trial: Trial, ticket) -> None:
        """A withdrawn trial: no longer queued, nor part of the progress total."""
        del self.scans[i].queued[trial]
        self.owner.pop(self.key(*ticket.spec))
        if self._joins_total(trial[1]):
            self.progress.total -= 1

    def finished(self, t: TrialResult) -> None:
        """A streaming trial has ended: its outcome is known, and its scan is reconciled with its plan."""
        owner = self.owner.pop(self.key(t.design, t.obj, t.scenario), None)
        if owner is None:
            self.kept.append(t)
            return
        i, trial = owner
        scan = self.scans[i]
        del scan.queued[trial]
        scan.known[trial] = outcome_under(t, self.runner.stop)
        scan.held[trial] = t
        if self.plan.multi and trial[1] == CERTIFIED:
            self.summary.certified_run += 1
        self.reconcile(i)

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
    their scan's plan reads them (the store holds what the scans read, whatever
    the timing); a Ctrl-C commits what finished first.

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
    if runner.path_points is not None and runner.path_points != store.path_points:
        raise ParameterError(f"the {runner.name} runner packs paths for {runner.path_points} path points and the "
                             f"store keeps {store.path_points}; valid: a store of {runner.path_points}")
    t0 = time.monotonic()
    sweep = _Sweep(grid, runner, store, (scenario or Scenario()).replace(mu=grid.mu), only, xcs, stream, every_s,
                   note, plan)
    summary = sweep.summary
    before = dict(runner.stats or {})
    for i in range(len(sweep.scans)):
        if runner.streaming:
            sweep.reconcile(i)
        else:
            sweep.queue_whole(i)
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
