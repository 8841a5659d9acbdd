"""Where a sweep's trials are solved: in this process (``local``) or as Ray tasks (``ray``).

An executor only moves the solving. The sweep (:func:`.sweep.run_sweep`) still
decides which trials the store lacks, and the driver process alone writes every
finished result into the store, so a Ray sweep resumes, skips and keys its rows
exactly as a local one does and gives the same table.

With ``ray`` each round of the sweep is cut into tasks of ``task_trials``
trials; a task runs the backend's own batch function on a worker and returns
its results, which the driver commits as tasks finish (in completion order; the
store does not depend on it). ``address`` connects to an existing cluster
(``ray.init(address=...)``, e.g. ``auto`` on a cluster node or
``ray://head:10001``); without it a local Ray instance with ``num_cpus`` worker
CPUs is started, and shut down afterwards. Workers must have this package
installed (``pip install -e ".[cluster]"``).

Ray is an optional dependency (the ``[cluster]`` extra); it is imported only
when a Ray executor is entered.

A task solves in a helper process that the Ray worker spawns once and reuses,
never in the Ray worker itself: the analytic runner forks a worker pool, and a
fork of a Ray worker (many threads, Ray's signal handlers) can deadlock on a
lock another thread held at the fork, after which the pool's terminate waits on
it forever. A spawned helper is a fresh single-threaded interpreter, so the
backend's own pool forks from it safely.

Entered on the main thread, the executor waits at most ``start_timeout_s`` for
Ray to come up (or to connect) and otherwise raises :class:`RayStartError` with
one line, which the CLI reports as an error (exit 2): a sweep never waits
forever for its instance.
A local instance is started with ``address="local"``, so neither ``RAY_ADDRESS``
nor the last ``ray start``'s address file in Ray's temporary directory can send
it to a dead cluster; ``temp_dir`` gives it a session directory of its own.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace

from compliant_grasp.analysis.store import DEFAULT_PATH_POINTS, slim_trial
from compliant_grasp.models import MissingDependencyError, ParameterError, Spec, TrialResult

from .pool import Unfinished
from .runners import Runner

EXECUTORS = ("local", "ray")
TASK_TRIALS = 512  # trials per Ray task: about 0.1 s of analytic work, a few s of engine work
# Seconds a Ray instance may take to come up or accept the connection [s]: a local instance needs
# seconds, and the bound leaves a loaded machine many times that.
START_TIMEOUT_S = 120.0


class RayStartError(ParameterError):
    """Ray did not come up (or refused the connection) within the executor's start timeout.

    A ParameterError, so the CLI reports it in one line and exits 2, like the
    address or CPU count that the user can change to fix it.
    """


def _solve(run, specs: list[Spec], path_points: int) -> list[TrialResult]:
    """One task: every trial of specs through the backend's run function, paths slimmed."""
    return [slim_trial(t, path_points) for group in run(specs) for t in group]


def _solve_pickled(blob: bytes) -> list[TrialResult]:
    """:func:`_solve` on ``(run, specs, path_points)`` cloudpickled (run is a closure, beyond plain pickle)."""
    from ray import cloudpickle

    return _solve(*cloudpickle.loads(blob))


# The Ray worker's helper process, spawned by the worker's first task and reused by the ones after it.
_helper: ProcessPoolExecutor | None = None
ORPHAN_POLL_S = 1.0  # how often a helper checks that its Ray worker still lives [s]


def _exit_with(parent_pid: int) -> None:
    """Helper initializer: end this process once its Ray worker (parent_pid) is gone.

    The helper's end of its task queue never sees end-of-file (it holds the
    queue's write end as well), so a helper whose worker was killed would wait
    on it forever; a daemon thread polls the parent instead.
    """
    def watch():
        while os.getppid() == parent_pid:
            time.sleep(ORPHAN_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-ray-worker", daemon=True).start()


def _spawn_helper() -> ProcessPoolExecutor:
    """A one-process pool, spawned (a fresh interpreter, not a fork), that ends when this process is gone."""
    return ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"), initializer=_exit_with, initargs=(os.getpid(),))


def _solve_in_helper(run, specs: list[Spec], path_points: int) -> list[TrialResult]:
    """The Ray task: :func:`_solve` in this worker's spawned helper process (see the module docstring).

    A helper that died (BrokenProcessPool) is replaced once for the task; a
    second failure propagates, so the driver's ``ray.get`` raises it.
    """
    global _helper
    from ray import cloudpickle

    blob = cloudpickle.dumps((run, specs, path_points))
    for attempt in (0, 1):
        if _helper is None:
            _helper = _spawn_helper()
        try:
            return _helper.submit(_solve_pickled, blob).result()
        except BrokenProcessPool:
            _helper.shutdown(wait=False, cancel_futures=True)
            _helper = None
            if attempt:
                raise


def _init_within(ray, timeout_s: float, **kwargs) -> None:
    """``ray.init(**kwargs)``, given at most timeout_s [s] when called on the main thread.

    ray.init must run on the thread that uses Ray (a connection made on another
    thread hangs the calls after it), so the bound is a SIGALRM timer whose
    handler raises RayStartError inside the waiting ray.init, and again every
    second after (a retry loop inside Ray may catch the first); the previous
    handler and timer are restored afterwards. On another thread no timer can
    be set and ray.init is called unbounded. Errors ray.init raises become a
    RayStartError with their first line. A half-started local instance is
    ended by Ray's reaper when this process exits.
    """
    if kwargs.get("address") not in (None, "local"):
        where = f"the Ray cluster at {kwargs['address']}"
        hint = "is the address right and the cluster running?"
    else:
        where = "the local Ray instance"
        hint = (f"leftover Ray processes or a stale session directory (temp_dir={kwargs.get('_temp_dir')}) "
                f"are the usual causes")

    def expired(signum, frame):
        raise RayStartError(f"{where} did not come up within start_timeout_s={timeout_s:g} s; {hint}")

    bounded = threading.current_thread() is threading.main_thread()
    if bounded:
        previous = signal.signal(signal.SIGALRM, expired)
        signal.setitimer(signal.ITIMER_REAL, timeout_s, 1.0)
    try:
        ray.init(**kwargs)
    except RayStartError:
        raise
    except Exception as e:
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise RayStartError(f"{where} did not come up: {first}") from None
    finally:
        if bounded:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


@dataclass
class ExecutorStats:
    """What an executor did: tasks submitted, trials solved, seconds spent waiting for tasks."""

    tasks: int = 0
    trials: int = 0
    wall_s: float = 0.0


class LocalExecutor:
    """Solve in this process: the runner unchanged."""

    name = "local"

    def __init__(self):
        self.stats = ExecutorStats()

    def __enter__(self) -> "LocalExecutor":
        return self

    def __exit__(self, *exc) -> None:
        pass

    def wrap(self, runner: Runner) -> Runner:
        return runner

    def line(self) -> str:
        return "executor local"


class RayExecutor:
    """Solve as Ray tasks; use as a context manager (connects on enter, shuts a local instance down on exit).

    address: an existing cluster's address, or None to start a local instance.
    num_cpus: CPUs of the local instance (ignored with address; None: all).
    task_trials: trials per task, >= 1.
    task_cpus: CPUs each task reserves (the engine's batch uses every thread
        of its worker's machine; reserve that many on a cluster to avoid
        oversubscription), > 0.
    path_points: path points the store keeps (see :func:`_slim`).
    temp_dir: Ray's root temporary directory for a local instance (absolute,
        short: Ray's socket paths inside it have a length limit; None: Ray's
        default). Ignored with address.
    start_timeout_s: the most seconds entering waits for Ray [s], > 0 (None:
        ``START_TIMEOUT_S``).
    """

    name = "ray"

    def __init__(self, address: str | None = None, num_cpus: int | None = None, task_trials: int = TASK_TRIALS,
                 task_cpus: float = 1.0, path_points: int = DEFAULT_PATH_POINTS, stream=None,
                 temp_dir: str | None = None, start_timeout_s: float | None = None):
        if not (isinstance(task_trials, int) and task_trials >= 1):
            raise ParameterError(f"task_trials={task_trials!r} is out of range; valid: an integer >= 1")
        if not task_cpus > 0:
            raise ParameterError(f"task_cpus={task_cpus!r} is out of range; valid: > 0")
        if num_cpus is not None and not (isinstance(num_cpus, int) and num_cpus >= 1):
            raise ParameterError(f"num_cpus={num_cpus!r} is out of range; valid: an integer >= 1")
        start_timeout_s = START_TIMEOUT_S if start_timeout_s is None else start_timeout_s
        if not start_timeout_s > 0:
            raise ParameterError(f"start_timeout_s={start_timeout_s!r} is out of range; valid: > 0 [s]")
        if temp_dir is not None and not str(temp_dir).startswith("/"):
            raise ParameterError(f"temp_dir={temp_dir!r} is out of range; valid: an absolute path")
        self.temp_dir, self.start_timeout_s = temp_dir, start_timeout_s
        self.address, self.num_cpus = address, num_cpus
        self.task_trials, self.task_cpus, self.path_points = task_trials, task_cpus, path_points
        self.stream = stream if stream is not None else sys.stderr
        self.stats = ExecutorStats()
        self._ray = None
        self._started = False

    def __enter__(self) -> "RayExecutor":
        try:
            import ray
        except ImportError:
            raise MissingDependencyError("the ray executor needs Ray: pip install -e \".[cluster]\"") from None
        self._started = not ray.is_initialized()
        if self._started:
            kw = dict(include_dashboard=False, log_to_driver=False, configure_logging=False)
            if self.address:
                _init_within(ray, self.start_timeout_s, address=self.address, **kw)
            else:
                _init_within(ray, self.start_timeout_s, address="local", num_cpus=self.num_cpus,
                             _temp_dir=self.temp_dir, **kw)
        self._ray = ray
        self._remote = ray.remote(num_cpus=self.task_cpus)(_solve_in_helper)
        cpus = ray.cluster_resources().get("CPU", 0)
        where = f"cluster at {self.address}" if self.address else "a local Ray instance"
        self.stream.write(f"executor ray: {where}, {cpus:g} CPUs, {self.task_trials} trials per task\n")
        return self

    def __exit__(self, *exc) -> None:
        if self._started and self._ray is not None:
            self._ray.shutdown()
        self._ray = None

    def wrap(self, runner: Runner) -> Runner:
        """The runner with its run function spread over Ray tasks (every other field kept)."""
        if self._ray is None:
            raise RuntimeError("RayExecutor.wrap needs the executor entered (use it as a context manager)")
        ray, remote = self._ray, self._remote
        run_ref = ray.put(runner.run)

        def run(specs) -> Iterator[list[TrialResult]]:
            t0 = time.monotonic()
            specs = list(specs)  # a streaming sweep's queue: what is queued now (the sweep reruns for the rest)
            size = self.task_trials
            pending = [remote.remote(run_ref, specs[i:i + size], self.path_points)
                       for i in range(0, len(specs), size)]
            self.stats.tasks += len(pending)
            try:
                while pending:
                    done, pending = ray.wait(pending, num_returns=1)
                    results = ray.get(done[0])
                    self.stats.trials += len(results)
                    yield results
            finally:
                for ref in pending:  # the sweep stopped early: do not leave work running
                    ray.cancel(ref)
                self.stats.wall_s += time.monotonic() - t0

        return replace(runner, run=run, path_points=self.path_points)

    def line(self) -> str:
        s = self.stats
        return f"executor ray: {s.tasks} tasks, {s.trials} trials, {s.wall_s:.1f} s in tasks"


def make_executor(name: str = "local", address: str | None = None, num_cpus: int | None = None,
                  task_trials: int = TASK_TRIALS, task_cpus: float = 1.0, stream=None, temp_dir: str | None = None,
                  start_timeout_s: float | None = None):
    """The executor named ``local`` or ``ray`` (see :class:`RayExecutor` for the rest)."""
    if name == "local":
        return LocalExecutor()
    if name == "ray":
        return RayExecutor(address, num_cpus, task_trials, task_cpus, stream=stream, temp_dir=temp_dir,
                           start_timeout_s=start_timeout_s)
    raise ParameterError(f"executor={name!r} is not known; valid: {', '.join(EXECUTORS)}")
