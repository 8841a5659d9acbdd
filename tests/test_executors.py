"""Executors: a Ray sweep writes the same store as a local one; slimmed paths store the same bytes."""

import sqlite3
import sys
import time

import pytest

from compliant_grasp.analysis.runs.executors import RayExecutor, _slim, make_executor
from compliant_grasp.analysis.solver.trials import run_trial
from compliant_grasp.analysis.store import ResultStore, pack_path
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
    slim = _slim(t, 12)
    for full, small in ((t.right, slim.right), (t.left, slim.left)):
        assert len(small.path) <= 12
        assert pack_path(small.path, 12) == pack_path(full.path, 12)
    assert slim.outcome == t.outcome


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


def test_ray_sweep_equals_local_sweep(tmp_path):
    pytest.importorskip("ray", reason="Ray is the optional [cluster] extra; install it to run this test")
    local, remote = tmp_path / "local.sqlite", tmp_path / "ray.sqlite"
    t0 = time.monotonic()
    _sweep(local)
    t_local = time.monotonic() - t0
    t0 = time.monotonic()
    with RayExecutor(num_cpus=2, task_trials=16, stream=NULL) as ex:
        _sweep(remote, ex.wrap)
        stats = ex.stats
    t_ray = time.monotonic() - t0
    rows = _table(local)
    print(f"ray: {stats.tasks} tasks, {stats.trials} trials, {t_ray:.1f} s (local {t_local:.1f} s)")
    with ResultStore(local) as s:
        assert s.count("analytic") > 50 and s.count("engine") >= 4
    assert stats.tasks > 4 and stats.trials == len(rows)
    assert _table(remote) == rows
