"""Sweep orchestration: run a design grid on a backend, skipping what the store holds.

A *cell* is one xc scan: a design (phi1, phi2, k1/k2), an object radius and a
scenario. Its xc values come from :func:`models.xc_scan` (outside in, pruned by
geometry). A backend runner either takes whole scans at once (the analytic
solver: every xc of every cell is solved, so every reading can be applied
later), or streams (the engine): each cell keeps a few xc values in flight on
one queue that the backend reads while it runs, the next xc of a cell joining
as one of its trials fails, and the cell stops at its first success under the
runner's ``stop`` reading, as the paper's scan does (the trials still in flight
then finish and are stored too). Every weaker reading succeeds there too, so
the stored trials give the ``(xc)max`` of the stop reading and of every weaker
one, and the outcome just outside it; stricter readings need whole scans (``stop=None``), which
:func:`run_sweep` can run for chosen cells only.

With ``link1_policy=actuate`` only trials whose first contact is on link 1 push
differently (problem.md section 2, item 3); a stored ``push`` trial of the same
backend and options without a link-1 first contact *is* the ``actuate`` trial,
and is used instead of solving again (:func:`actuate_reusable`).
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, ContactSite, FingerDesign, FingersOption, GraspObject, Link1Policy, NotBuiltError, Outcome,
    Scenario, SweepGrid, TrialQueue, TrialResult, xc_scan,
)

from .store import ResultStore, StoredTrial

Spec = tuple[FingerDesign, GraspObject, Scenario]
IN_FLIGHT = 3000  # trials in flight in a streaming sweep: the engine's 2048 slots stay full


@dataclass
class Runner:
    """A backend as the sweep sees it.

    name: the backend name stored with each row ('analytic' or 'engine').
    options: the backend's options (part of every row's key), or None.
    run: maps a list of trials to an iterator of lists of finished results
        (each list is committed at once; yield as soon as results finish).
    chunk: xc values per cell in flight (0: as many as keep about IN_FLIGHT trials in
        flight, see :func:`lookahead`), or None for whole scans at once.
    stop: with a chunk, the (reading, fingers) whose first success ends a scan.
    """

    name: str
    options: dict | None
    run: Callable[[list[Spec]], Iterator[list[TrialResult]]]
    chunk: int | None = None
    stop: tuple[ClosureReading, FingersOption] = (TWO_POINT, FingersOption.INDEPENDENT)


def _solve_chunk(specs: list[Spec]) -> list[TrialResult]:
    from compliant_grasp.analysis import solver

    return list(solver.run_trials(specs))


def guarded_map(fn, chunks: list[list], workers: int, timeout_s: float, on_timeout, item_timeout_s: float = 5.0,
                skip=lambda item: False, ahead: int = 4) -> Iterator[list]:
    """fn over chunks on worker processes, yielding each chunk's result in order as it is collected.

    At most ``ahead`` chunks per worker are submitted beyond the one being
    collected, so results never pile up in memory faster than the consumer
    takes them. A chunk not done within timeout_s of being waited for
    (item_timeout_s for a single item) has its pool terminated: the chunks
    already done are kept, the other submitted ones retried item by item, the
    unsubmitted ones as they are; an item that times out alone, or for which
    ``skip(item)`` is then true, yields ``[on_timeout(item)]`` instead. One
    hanging item therefore cannot stall a sweep.
    """
    import collections
    import multiprocessing as mp

    queue = collections.deque(c for c in chunks if c)
    while queue:
        retry: list[list] = []
        with mp.get_context("fork").Pool(workers) as pool:
            inflight: collections.deque = collections.deque()
            while queue or inflight:
                while queue and len(inflight) < ahead * workers:
                    c = queue.popleft()
                    inflight.append((c, pool.apply_async(fn, (c,))))
                chunk, h = inflight.popleft()
                try:
                    result = h.get(timeout=timeout_s if len(chunk) > 1 else item_timeout_s)
                except mp.TimeoutError:
                    if len(chunk) == 1:
                        yield [on_timeout(chunk[0])]
                    else:
                        retry += [[item] for item in chunk]
                    for c, other in inflight:
                        if other.ready():
                            yield other.get()
                        else:
                            retry += [[item] for item in c]
                    pool.terminate()
                    break
                del h  # the collected result lives on only in the consumer
                yield result
        rest, queue = retry + list(queue), collections.deque()
        for c in rest:
            if len(c) == 1 and skip(c[0]):
                yield [on_timeout(c[0])]
            else:
                queue.append(c)


NOT_STORED = "not stored: "  # results whose message starts so are counted as errors but never stored


def _timed_out(spec: Spec, message: str) -> TrialResult:
    """An error trial for a push the solver did not finish: never counted as an outcome, never stored."""
    from compliant_grasp.models import Ending, Finger, FingerResult, Status

    design, obj, scenario = spec
    right, left = (FingerResult(f, Ending.JAMMED, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, (),
                                status=Status.ERROR, message=NOT_STORED + message) for f in (Finger.RIGHT, Finger.LEFT))
    return TrialResult("analytic", design, obj, scenario, right, left)


def analytic_runner(workers: int | None = None, step: int = 128, timeout_s: float = 30.0) -> Runner:
    """The analytic solver, whole scans at once, chunks of step trials on worker processes (one per CPU).

    A trial the solver does not finish within 5 s alone (see :func:`guarded_map`) is reported as an
    error and not stored, and so are the rest of its scan's trials, so that a rerun retries them.
    """
    try:
        from compliant_grasp.analysis import solver
    except ModuleNotFoundError as e:
        raise NotBuiltError(f"the analytic backend is not built yet ({e})") from None
    if not hasattr(solver, "run_trials"):
        raise NotBuiltError("the analytic backend has no run_trials(specs) batch function yet")
    n = workers or os.cpu_count() or 1

    def run(specs: list[Spec]) -> Iterator[list[TrialResult]]:
        hung: set[tuple] = set()

        def cell(spec):
            d, o, _ = spec
            return (d.phi1_deg, d.phi2_deg, d.k_ratio, o.r)

        def timed_out(spec):
            if cell(spec) in hung:
                return _timed_out(spec, "skipped: another trial of this xc scan did not finish")
            hung.add(cell(spec))
            return _timed_out(spec, "the analytic solver did not finish this trial within 5 s")

        chunks = [specs[i:i + step] for i in range(0, len(specs), step)]
        yield from guarded_map(_solve_chunk, chunks, n, timeout_s, timed_out, skip=lambda spec: cell(spec) in hung)

    return Runner("analytic", getattr(solver, "SOLVER_OPTIONS", None), run, None)


def engine_runner(engine_options=None, chunk: int | None = None, stop=(TWO_POINT, FingersOption.INDEPENDENT)) -> Runner:
    """The MuJoCo driver's streaming sweep: chunk xc values per cell in flight (None: enough to keep
    the batch full, see :func:`lookahead`), each scan ending at its first success under stop (the
    paper's scan, under the default reading)."""
    try:
        from compliant_grasp import sim
    except ModuleNotFoundError as e:
        raise NotBuiltError(f"the engine backend is not built yet ({e})") from None
    batch = getattr(sim, "run_trials", None)
    if batch is None:
        raise NotBuiltError("the engine backend has no run_trials(specs, options) batch function yet")
    from compliant_grasp.models import EngineOptions

    opts = engine_options or getattr(sim, "DEFAULT_OPTIONS", None) or EngineOptions()

    def run(specs) -> Iterator[list[TrialResult]]:
        yield from batch(specs, opts)

    return Runner("engine", opts.as_dict(), run, chunk or 0, stop)


def lookahead(runner: Runner, scans: int) -> int:
    """xc values per cell in flight: the runner's chunk, or enough for about IN_FLIGHT trials over the
    scans still running (so the batch stays full as scans finish)."""
    return runner.chunk or max(2, math.ceil(IN_FLIGHT / max(scans, 1)))


def actuate_reusable(push: StoredTrial | TrialResult) -> bool:
    """Whether a push trial is also the actuate trial: neither finger's first contact is on link 1."""
    return ContactSite.LINK1 not in (push.right.first_contact, push.left.first_contact)


def succeeds(trial: StoredTrial | TrialResult, stop: tuple[ClosureReading, FingersOption]) -> bool:
    """Success under a (reading, fingers) pair; judging success never needs the path."""
    t = trial.trial() if isinstance(trial, StoredTrial) else trial
    return t.outcome_under(*stop)[0] is Outcome.SUCCESS


@dataclass
class SweepSummary:
    """What one sweep (backend, link-1 policy) did."""

    backend: str
    link1_policy: str
    cells: int
    trials_run: int = 0
    skipped_stored: int = 0
    reused_push: int = 0
    errors: int = 0
    wall_s: float = 0.0
    error_messages: list[str] = field(default_factory=list)
    note: str = ""

    def line(self) -> str:
        note = f", {self.note}" if self.note else ""
        return (f"{self.backend} ({self.link1_policy}{note}): {self.cells} scans, {self.trials_run} trials run, "
                f"{self.skipped_stored} skipped as stored, {self.reused_push} reused from push, "
                f"{self.errors} errors, wall time {self.wall_s:.1f} s")

    def to_json(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "error_messages"} | {
            "first_errors": self.error_messages[:5]}


class Progress:
    """A progress bar on a terminal, plain lines every ``every_s`` seconds otherwise."""

    def __init__(self, label: str, total: int, stream=None, every_s: float = 10.0):
        self.label, self.total, self.done = label, max(total, 1), 0
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_s = every_s
        self.t0 = self.last = time.monotonic()

    def advance(self, n: int, force: bool = False) -> None:
        self.done += n
        now = time.monotonic()
        if self.tty:
            width = 30
            frac = min(self.done / self.total, 1.0)
            bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
            self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} ({now - self.t0:.0f} s)")
            self.stream.flush()
        elif force or now - self.last >= self.every_s:
            self.stream.write(f"{self.label}: {self.done}/{self.total} trials, {now - self.t0:.0f} s\n")
            self.stream.flush()
            self.last = now

    def finish(self) -> None:
        if self.tty:
            self.stream.write("\n")
        else:
            self.advance(0, force=True)


def cells(grid: SweepGrid) -> list[tuple[FingerDesign, float]]:
    """The grid's scans: every design at every radius."""
    return [(d, r) for r in grid.radii for d in grid.designs()]


def run_sweep(grid: SweepGrid, runner: Runner, store: ResultStore, scenario: Scenario | None = None,
              stream=None, every_s: float = 10.0, commit_s: float = 0.2, only=None, xcs=None,
              note: str = "") -> SweepSummary:
    """Run every trial of the grid the store lacks; commit finished results at least every commit_s seconds.

    A kill loses at most the trials in flight and those finished in the last
    commit_s seconds (one transaction per commit keeps a 300k-trial sweep from
    spending its time in commits).

    grid: the designs, radii and xc step; its mu overrides the scenario's.
    scenario: push speed, travel limit and link-1 policy (default: the paper's).
    stream: where progress goes (default stderr).
    only: (phi1, phi2, k_ratio, r) cells to run, or None for every cell of the grid.
    note: what this sweep is, for its summary line (e.g. which cells).
    xcs: a function (design, r) -> the xc values to scan (descending, a subset of
        ``xc_scan``'s), or None for the whole scan (the sensitivity study's window).
    """
    scenario = (scenario or Scenario()).replace(mu=grid.mu)
    policy = scenario.link1_policy
    push_scenario = scenario.replace(link1_policy=Link1Policy.PUSH)
    t0 = time.monotonic()
    wanted = None if only is None else set(only)
    scans = [(d, r, list(xc_scan(d, r, grid.xc_step) if xcs is None else xcs(d, r))) for d, r in cells(grid)
             if wanted is None or (d.phi1_deg, d.phi2_deg, d.k_ratio, r) in wanted]
    summary = SweepSummary(runner.name, policy.value, len(scans), note=note)

    # what the store held when the sweep began (without paths); trials run now are not kept in memory
    # (with their paths they grew a full-grid run by gigabytes): each xc is visited once
    stored: dict[str, StoredTrial] = {s.key: s for s in store.trials(runner.name)}
    progress = Progress(f"{runner.name} ({policy.value})", sum(len(x) for _, _, x in scans), stream, every_s)
    pos = [0] * len(scans)

    def known(design, obj) -> tuple[StoredTrial | None, bool]:
        """The stored trial (or the reusable push trial, flagged True), or None."""
        hit = stored.get(store.key(runner.name, design, obj, scenario, runner.options))
        if hit is not None or policy is Link1Policy.PUSH:
            return hit, False
        push = stored.get(store.key(runner.name, design, obj, push_scenario, runner.options))
        if push is not None and actuate_reusable(push):
            return push, True
        return None, False

    streaming = runner.chunk is not None
    running = len(scans)  # scans not finished, for the lookahead
    queue = TrialQueue()
    owner: dict[str, int] = {}
    flying = [0] * len(scans)
    finished = [False] * len(scans)
    closed = [False] * len(scans)

    def fill(i: int) -> None:
        """Queue cell i's next xc values (up to its share in flight), skipping what the store holds."""
        nonlocal running
        design, r, xcs = scans[i]
        ahead = lookahead(runner, running) if streaming else None
        while not finished[i] and pos[i] < len(xcs) and (ahead is None or flying[i] < ahead):
            obj = GraspObject(r, float(xcs[pos[i]]))
            pos[i] += 1
            hit, reused = known(design, obj)
            if hit is None:
                queue.put((design, obj, scenario))
                if streaming:
                    owner[store.key(runner.name, design, obj, scenario, runner.options)] = i
                flying[i] += 1
                continue
            if reused:
                summary.reused_push += 1
            else:
                summary.skipped_stored += 1
            progress.advance(1)
            if streaming and succeeds(hit, runner.stop):
                finished[i] = True
        if not closed[i] and (finished[i] or (pos[i] >= len(xcs) and flying[i] == 0)):
            closed[i] = True
            running -= 1

    for i in range(len(scans)):
        fill(i)
    pending: list[TrialResult] = []
    last = time.monotonic()
    while len(queue):  # a backend that reads the queue lazily drains it in one run
        for results in runner.run(queue if streaming else list(queue)):
            pending.extend(t for t in results if not t.right.message.startswith(NOT_STORED))
            for t in results:
                summary.trials_run += 1
                if t.status.value == "error":
                    summary.errors += 1
                    summary.error_messages.append(f"{t.design} {t.obj}: {t.message}")
                key = store.key(runner.name, t.design, t.obj, t.scenario, runner.options) if streaming else None
                if key in owner:
                    i = owner.pop(key)
                    flying[i] -= 1
                    finished[i] = finished[i] or succeeds(t, runner.stop)
                    fill(i)
            if time.monotonic() - last >= commit_s:
                store.put(pending, runner.options)
                progress.advance(len(pending))
                pending, last = [], time.monotonic()
    store.put(pending, runner.options)
    progress.advance(len(pending))
    progress.finish()
    summary.wall_s = time.monotonic() - t0
    return summary
