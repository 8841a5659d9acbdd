"""Executors: a Ray sweep writes the same store as a local one; slimmed paths store the same bytes.

The Ray sweep runs in a child process with a wall-time limit and a Ray
temporary directory of its own, so that a hang fails the test instead of the
run, and every process of its instance is ended afterwards, also after a
failure.
"""

import importlib.util
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
import types
from dataclasses import asdict
from pathlib import Path

import pytest

from compliant_grasp.analysis import cli
from compliant_grasp.analysis.runs import executors
from compliant_grasp.analysis.runs.executors import RayExecutor, RayStartError, make_executor
from compliant_grasp.analysis.store import slim_trial
from compliant_grasp.analysis.solver import run_trial
from compliant_grasp.analysis.store import DEFAULT_PATH_POINTS, ResultStore, pack_path
from compliant_grasp.analysis.jobs import validate
from compliant_grasp.analysis.runs import analytic_runner, engine_runner, run_sweep
from compliant_grasp.models import FingerDesign, GraspObject, MissingDependencyError, ParameterError, Scenario, SweepGrid

TINY = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.05)
ENGINE_GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.1)
ENGINE_CELLS = [(45.0, 45.0, 1.0, 0.5), (0.0, 45.0, 1.0, 0.5)]
NULL = open("/dev/null", "w")


def _table(path):
    """Every row's content by key, interned texts resolved (ids and timestamps left out)."""
    with sqlite3.connect(path) as db:
        cur = db.execute("SELECT * FROM trials_readable ORDER BY key")
        names = [d[0] for d in cur.description]
        return [tuple(v for n, v in zip(names, row) if n not in ("id", "created")) for row in cur]


@pytest.mark.parametrize("xc", [0.0, 0.3, 0.55])
def test_slimmed_trial_stores_the_same_path_bytes(xc):
    t = run_trial(FingerDesign(25, 45, 0.1), GraspObject(0.9, xc), Scenario())
    slim = slim_trial(t, 12)
    for full, small in ((t.right, slim.right), (t.left, slim.left)):
        assert len(small.path) <= 12
        assert pack_path(small.path, 12) == pack_path(full.path, 12)
    assert slim.outcome == t.outcome


def test_analytic_workers_return_paths_as_the_store_keeps_them(tmp_path):
    """The analytic runner's workers slim their trials' paths: the main process gets at most DEFAULT_PATH_POINTS
    steps per finger and stores the same rows as from the full solves."""
    specs = [(FingerDesign(25, 45, 0.1), GraspObject(0.9, xc), Scenario()) for xc in (0.0, 0.3, 0.55)]
    got = [t for group in analytic_runner(workers=1).run(specs) for t in group]
    assert all(0 < len(f.path) <= DEFAULT_PATH_POINTS for t in got for f in (t.right, t.left) if f.first_contact.value != "none")
    full = [run_trial(*spec) for spec in specs]
    assert any(len(t.right.path) > DEFAULT_PATH_POINTS for t in full)  # the slimming does something
    for name, trials in (("slim", got), ("full", full)):
        with ResultStore(tmp_path / f"{name}.sqlite") as store:
            store.put(trials)
    assert _table(tmp_path / "slim.sqlite") == _table(tmp_path / "full.sqlite")


def test_unknown_executor_names_the_choices():
    with pytest.raises(ParameterError, match="local, ray"):
        make_executor("dask")


def test_ray_missing_is_reported_with_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(MissingDependencyError, match=r"\[cluster\]"):
        with RayExecutor(num_cpus=1):
            pass


def _sweep(path, wrap=lambda runner: runner):
    """The tiny grid on the analytic solver, two of its cells on the engine (coarser xc step)."""
    with ResultStore(path) as store:
        run_sweep(TINY, wrap(analytic_runner()), store, stream=NULL)
        run_sweep(ENGINE_GRID, wrap(engine_runner()), store, stream=NULL, only=ENGINE_CELLS)


RAY_LIMIT_S = 240.0  # wall time [s] of the child's whole Ray sweep, start and shutdown included
RAY_START_S = 90.0  # the executor's own bound on its instance coming up [s]


def _ray_child(store: str, temp_dir: str, stats_path: str) -> None:
    """The child process: the same sweeps through a local 2-CPU Ray instance under temp_dir, stats to stats_path."""
    import ray

    try:
        with RayExecutor(num_cpus=2, task_trials=16, stream=sys.stderr, temp_dir=temp_dir,
                         start_timeout_s=RAY_START_S) as ex:
            _sweep(store, ex.wrap)
    finally:
        if ray.is_initialized():
            ray.shutdown()
    Path(stats_path).write_text(json.dumps(asdict(ex.stats)))


def _instance_pids(temp_dir: str) -> set[int]:
    """Processes of the Ray instance under temp_dir: those naming it or holding a file in it.

    Ray renames its agents and workers (``ray::...``), so a file they hold open
    (their logs, under the session directory) is what ties them to the instance.
    """
    pids = set()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            if temp_dir in (proc / "cmdline").read_bytes().decode(errors="replace"):
                pids.add(int(proc.name))
                continue
            for fd in (proc / "fd").iterdir():
                if os.readlink(fd).startswith(temp_dir):
                    pids.add(int(proc.name))
                    break
        except OSError:  # gone, or not ours to read
            continue
    return pids


def _end_instance(child: subprocess.Popen, temp_dir: str, wait_s: float = 15.0) -> set[int]:
    """Kill the child's process group and every process of the instance under temp_dir; the pids that were left.

    Each pid is one this test started (the child, or a process holding a file
    in its own temporary directory), signalled by its id.
    """
    if child.poll() is None:
        os.killpg(child.pid, signal.SIGKILL)
        child.wait()
    deadline, left = time.monotonic() + wait_s, set()
    while pids := _instance_pids(temp_dir):  # let a shut-down instance exit on its own first
        if time.monotonic() > deadline:
            left |= pids
            for pid in pids:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            if time.monotonic() > deadline + 10.0:
                break
        time.sleep(0.2)
    return left


def _need_ray():
    """Skip without Ray, except in CI, which installs the [cluster] extra so that this path is tested."""
    if importlib.util.find_spec("ray") is None:
        if os.environ.get("CI"):
            pytest.fail("Ray is missing in CI: .ci/run installs the [cluster] extra")
        pytest.skip("Ray is the optional [cluster] extra; install it to run this test")


def test_ray_sweep_equals_local_sweep(tmp_path):
    _need_ray()
    local, remote, stats_path = tmp_path / "local.sqlite", tmp_path / "ray.sqlite", tmp_path / "stats.json"
    t0 = time.monotonic()
    _sweep(local)
    t_local = time.monotonic() - t0
    # Short and new: Ray's socket paths under it must stay within the unix socket limit, and no other
    # run's session directory or address file can be found in it.
    temp_dir = tempfile.mkdtemp(prefix="cgray", dir="/tmp")
    # A dead address in RAY_ADDRESS: the local instance must ignore it.
    env = dict(os.environ, RAY_ADDRESS="127.0.0.1:1")
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import test_executors as t; "
            "t._ray_child(*sys.argv[2:])")
    t0 = time.monotonic()
    child = subprocess.Popen([sys.executable, "-c", code, str(Path(__file__).parent), str(remote), temp_dir,
                              str(stats_path)], env=env, start_new_session=True,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    finished = False
    try:
        try:
            out, _ = child.communicate(timeout=RAY_LIMIT_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the Ray sweep did not finish within {RAY_LIMIT_S:g} s (Ray's logs: {temp_dir})")
        t_ray = time.monotonic() - t0
        assert child.returncode == 0, f"the Ray sweep failed (exit {child.returncode}):\n{out[-3000:]}"
        finished = True
    finally:
        left = _end_instance(child, temp_dir)
        if finished:  # a failed run keeps Ray's logs for diagnosis
            shutil.rmtree(temp_dir, ignore_errors=True)
    stats = json.loads(stats_path.read_text())
    rows = _table(local)
    print(f"ray: {stats['tasks']} tasks, {stats['trials']} trials, {t_ray:.1f} s (local {t_local:.1f} s)")
    with ResultStore(local) as s:
        assert s.count("analytic") > 50 and s.count("engine") >= 4
    # every trial stored was solved by a task; an engine scan's trials past its first success are solved, not stored
    assert stats["tasks"] > 4 and stats["trials"] >= len(rows)
    assert _table(remote) == rows
    assert not left, f"processes of the shut-down Ray instance still running 15 s later: {sorted(left)}"


def _alive(pid: int) -> bool:
    """Whether pid runs (a zombie waiting to be reaped has ended)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def test_a_helper_ends_when_its_ray_worker_is_killed():
    # The child stands in for a Ray worker: it spawns its helper, learns the helper's pid, then is killed.
    code = ("import os, time; from compliant_grasp.analysis.runs.executors import _spawn_helper; "
            "print(_spawn_helper().submit(os.getpid).result(), flush=True); time.sleep(120)")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        helper = int(child.stdout.readline())
        assert helper != child.pid and _alive(helper)
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
        deadline = time.monotonic() + 10 * executors.ORPHAN_POLL_S + 5.0
        while _alive(helper) and time.monotonic() < deadline:
            time.sleep(0.1)
        alive = _alive(helper)
        if alive:
            os.kill(helper, signal.SIGKILL)
        assert not alive, "the helper outlived its killed worker"
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()


def _slow_ray(init):
    """A stand-in ``ray`` module whose init is the given function (nothing initialised yet)."""
    return types.SimpleNamespace(is_initialized=lambda: False, init=init)


def test_ray_start_timeout_raises_one_line_in_time(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", _slow_ray(lambda **kw: time.sleep(30)))
    before = signal.getsignal(signal.SIGALRM)
    t0 = time.monotonic()
    with pytest.raises(RayStartError, match=r"did not come up within start_timeout_s=0\.5 s") as e:
        with RayExecutor(num_cpus=1, start_timeout_s=0.5, temp_dir="/tmp/cgray-none", stream=NULL):
            pass
    assert time.monotonic() - t0 < 5.0
    assert "\n" not in str(e.value) and "/tmp/cgray-none" in str(e.value)
    assert signal.getsignal(signal.SIGALRM) is before  # the timer and its handler are put back
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_ray_init_error_is_one_line(monkeypatch):
    def refuse(**kw):
        raise ConnectionError("could not connect to 10.0.0.1:6379\nretried 5 times")

    monkeypatch.setitem(sys.modules, "ray", _slow_ray(refuse))
    with pytest.raises(RayStartError, match=r"^the Ray cluster at 10\.0\.0\.1:6379 did not come up: could not "
                                            r"connect to 10\.0\.0\.1:6379$"):
        with RayExecutor(address="10.0.0.1:6379", stream=NULL):
            pass


def test_cli_sweep_whose_ray_does_not_come_up_exits_2_with_one_line(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", _slow_ray(lambda **kw: time.sleep(30)))
    monkeypatch.setattr(executors, "START_TIMEOUT_S", 0.5)
    t0 = time.monotonic()
    rc = cli.main(["sweep", "--backend", "analytic", "--phi-step", "45", "--k-ratio", "1", "--r", "0.5",
                   "--executor", "ray", "--store", str(tmp_path / "s.sqlite")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and time.monotonic() - t0 < 5.0
    assert len(err) == 1 and "did not come up within start_timeout_s=0.5 s" in err[0], err


@pytest.mark.parametrize("kw, name", [({"start_timeout_s": 0.0}, "start_timeout_s"),
                                      ({"temp_dir": "ray-tmp"}, "temp_dir")])
def test_ray_executor_options_are_checked(kw, name):
    with pytest.raises(ParameterError, match=name):
        RayExecutor(**kw)


VALIDATE_GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.9,), xc_step=0.1)  # about 25 s here


def _validate_child(store: str, out: str, temp_dir: str) -> None:
    """The child process: validate on VALIDATE_GRID with every sweep's solving on a local 2-CPU Ray instance."""
    import ray

    try:
        with RayExecutor(num_cpus=2, task_trials=16, stream=sys.stderr, temp_dir=temp_dir,
                         start_timeout_s=RAY_START_S) as ex:
            validate(store, out, quick=True, stream=sys.stderr, executor=ex, grid=VALIDATE_GRID)
    finally:
        if ray.is_initialized():
            ray.shutdown()


def _validate_summary(out: Path) -> dict:
    """summary.json less what describes the run rather than its result: when it was generated, the store's
    path, size and rows held, and each sweep's wall time and engine work (counted where the engine ran) and rate."""
    d = json.loads((out / "summary.json").read_text())
    d.pop("generated")
    d["store"] = d["store"]["scan_trials"]
    d["sweeps"] = [{k: v for k, v in s.items() if k not in ("wall_s", "substeps", "batch_full", "rate_vs_raw")}
                   for s in d["sweeps"]]
    return d


def test_validate_through_ray_reports_what_a_local_validate_reports(tmp_path):
    """validate's executor options reach every sweep: a validate (on a small grid, through the same path as
    ``validate --quick --executor ray``) with its solving on a local Ray instance writes the local run's
    summary."""
    _need_ray()
    validate(tmp_path / "local.sqlite", tmp_path / "local", quick=True, stream=NULL, grid=VALIDATE_GRID)
    temp_dir = tempfile.mkdtemp(prefix="cgray", dir="/tmp")
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import test_executors as t; "
            "t._validate_child(*sys.argv[2:])")
    child = subprocess.Popen([sys.executable, "-c", code, str(Path(__file__).parent), str(tmp_path / "ray.sqlite"),
                              str(tmp_path / "ray"), temp_dir], env=dict(os.environ, RAY_ADDRESS="127.0.0.1:1"),
                             start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    finished = False
    try:
        try:
            out, _ = child.communicate(timeout=RAY_LIMIT_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the Ray validate did not finish within {RAY_LIMIT_S:g} s (Ray's logs: {temp_dir})")
        assert child.returncode == 0, f"the Ray validate failed (exit {child.returncode}):\n{out[-3000:]}"
        finished = True
    finally:
        left = _end_instance(child, temp_dir)
        if finished:
            shutil.rmtree(temp_dir, ignore_errors=True)
    local, remote = _validate_summary(tmp_path / "local"), _validate_summary(tmp_path / "ray")
    assert local["confusion"]["matched_trials"] > 0 and sum(s["trials_run"] for s in local["sweeps"]) > 200
    text = lambda v: json.dumps(v, sort_keys=True)  # NaN (an empty panel's maximum) equals itself
    assert set(local) == set(remote) and [k for k in local if text(local[k]) != text(remote[k])] == []
    assert not left, f"processes of the shut-down Ray instance still running 15 s later: {sorted(left)}"
