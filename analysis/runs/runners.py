"""The two backends as a sweep runs them: how trials are batched, and when a scan may stop."""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from compliant_grasp import sim
from compliant_grasp.sim import mjwarp
from compliant_grasp.analysis import solver
from compliant_grasp.analysis.store import DEFAULT_PATH_POINTS
from compliant_grasp.analysis.store.packing import packed_columns
from compliant_grasp.models import (
    TWO_POINT, ClosureReading, EngineOptions, FingersOption, ParameterError, Spec, TrialResult,
)

from .pool import Unfinished, guarded_map

BACKEND_MODULES = {solver.BACKEND: solver, sim.BACKEND: sim}  # both implement models.Backend


def backend_module(name: str, engine_impl: str = "c"):
    """The backend module of a name ('analytic', 'engine') and, for the engine, its implementation (one of
    ENGINE_IMPLS): all take the same arguments (models.Backend)."""
    if name not in BACKEND_MODULES:
        raise ParameterError(f"backend={name!r}; valid: {', '.join(BACKEND_MODULES)}")
    if name == sim.BACKEND and engine_impl == "mjwarp":
        return mjwarp
    return BACKEND_MODULES[name]

# The (reading, fingers) whose first success ends a streamed scan by default: the paper's scan under the
# default readings (problem.md section 5); every weaker reading succeeds there too.
STOP = (TWO_POINT, FingersOption.INDEPENDENT)
IN_FLIGHT = 3000  # trials in flight in a streaming sweep: the engine's 2048 slots stay full


@dataclass
class Runner:
    """A backend as the sweep sees it.

    name: the backend name stored with each row ('analytic', 'engine', or 'mjwarp': the engine on MuJoCo Warp).
    options: the backend's options (part of every row's key), or None.
    run: maps a list of trials to an iterator of lists of finished results
        (each list is committed at once; yield as soon as results finish); an
        :class:`Unfinished` in a list is a trial the backend gave up on.
    chunk: xc values per cell in flight (0: as many as keep about IN_FLIGHT trials in
        flight, see :func:`lookahead`), or None for whole scans at once.
    stop: with a chunk, the (reading, fingers) whose first success ends a scan.
    stats: the backend's running counts, or None: the engine's ``steps`` (substeps simulated),
        ``capacity`` (substeps its batch could have simulated in the same control steps) and ``step_s``
        (wall time in its batch's step calls).
    path_points: the path points its results' paths are packed for, where they are computed (a store of
        as many points inserts them as they are), or None: full paths.
    """

    name: str
    options: dict | None
    run: Callable[[list[Spec]], Iterator[list[TrialResult | Unfinished]]]
    chunk: int | None = None
    stop: tuple[ClosureReading, FingersOption] = STOP
    stats: dict | None = None
    path_points: int | None = None

    @property
    def streaming(self) -> bool:
        """Whether scans stream (a few xc values per cell in flight, stopping at the first success)."""
        return self.chunk is not None


def lookahead(runner: Runner, scans: int) -> int:
    """xc values per cell in flight: the runner's chunk, or enough for about IN_FLIGHT trials over the
    scans that stream (so the batch stays full as scans finish)."""
    return runner.chunk or max(2, math.ceil(IN_FLIGHT / max(scans, 1)))


def _solve_chunk(specs: list[Spec], path_points: int = DEFAULT_PATH_POINTS) -> list[TrialResult]:
    """A worker's chunk: its trials solved, each path packed for the store from the kernel's columns as it is
    solved (so the main process unpickles a blob per finger, and never unpacks, decimates nor compresses)."""
    pack = functools.partial(packed_columns, max_points=path_points)
    return [t for group in solver.run_trials(specs, path_pack=pack) for t in group]


def _cell(spec: Spec) -> tuple:
    design, obj, _ = spec
    return design.phi1_deg, design.phi2_deg, design.k_ratio, obj.r


def analytic_runner(workers: int | None = None, step: int = 128, timeout_s: float = 30.0) -> Runner:
    """The analytic solver, whole scans at once, chunks of step trials on worker processes (one per CPU), each
    worker returning its trials with their paths as a store of ``DEFAULT_PATH_POINTS`` keeps them.

    A trial the solver does not finish within 5 s alone (see :func:`guarded_map`) is reported as
    :class:`Unfinished` (an error, never stored), and so are the rest of its scan's trials, so that a
    rerun retries them.
    """
    n = workers or os.cpu_count() or 1

    def run(specs: list[Spec]) -> Iterator[list[TrialResult | Unfinished]]:
        hung: set[tuple] = set()

        def timed_out(spec: Spec) -> Unfinished:
            if _cell(spec) in hung:
                return Unfinished(spec, "skipped: another trial of this xc scan did not finish")
            hung.add(_cell(spec))
            return Unfinished(spec, "the analytic solver did not finish this trial within 5 s")

        chunks = [specs[i:i + step] for i in range(0, len(specs), step)]
        yield from guarded_map(_solve_chunk, chunks, n, timeout_s, timed_out, skip=lambda spec: _cell(spec) in hung)

    return Runner(solver.BACKEND, solver.SOLVER_OPTIONS, run, None, path_points=DEFAULT_PATH_POINTS)


ENGINE_IMPLS = ("c", "mjwarp")  # the engine's implementations: MuJoCo's C engine, MuJoCo Warp


def engine_runner(engine_options: EngineOptions | None = None, chunk: int | None = None,
                  stop: tuple[ClosureReading, FingersOption] = STOP, stats: dict | None = None,
                  impl: str = "c", path_points: int = DEFAULT_PATH_POINTS) -> Runner:
    """The MuJoCo driver's streaming sweep: chunk xc values per cell in flight (None: enough to keep
    the batch full, see :func:`lookahead`), each scan ending at its first success under stop (the
    paper's scan, under the default reading). stats: where the runner's ``stats`` accumulate (a new dict
    if None). impl: one of ENGINE_IMPLS; MJWarp's rows carry its own backend name and code version.
    path_points: the batch loop packs each push's path as it ends, for a store of as many path points."""
    opts = engine_options or sim.DEFAULT_OPTIONS
    stats = {} if stats is None else stats
    backend = mjwarp if impl == "mjwarp" else sim
    if backend is mjwarp:
        mjwarp.require()

    pack = functools.partial(packed_columns, max_points=path_points)

    def run(specs) -> Iterator[list[TrialResult]]:
        yield from backend.run_trials(specs, opts, stats=stats, path_pack=pack)

    return Runner(backend.BACKEND, opts.as_dict(), run, chunk or 0, stop, stats, path_points)
