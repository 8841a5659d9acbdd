"""A killed and resumed engine sweep reports what an uninterrupted one reports, under either engine scan.

A streamed engine scan ends at its first success (problem.md section 5); the
trials that happened to run beyond it depend on scheduling, do not belong to
the scan, and are not stored. A multi-fidelity scan (problem.md section 7.8)
stores the trials its plan reads, whatever else ran. So the stored rows, the
evaluated scans, the comparison and the report's summary (its store counts
included) are the same however the sweep was interrupted.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from compliant_grasp.analysis.evaluation import load_scans
from compliant_grasp.analysis.report.build import summary_json
from compliant_grasp.analysis.report.collect import collect
from compliant_grasp.analysis.runs import STOP, analytic_runner, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import EngineScan, Outcome, SweepGrid

GRID = SweepGrid(30.0, (0.1,), (0.9,), 2.0, 0.05)
CELLS = [(30.0, 30.0, 0.1, 0.9), (30.0, 60.0, 0.1, 0.9), (60.0, 30.0, 0.1, 0.9)]  # the grid's non-degenerate designs
KILL_AT = 1  # successes stored before the kill: that scan stops there when the sweep resumes
# the report's grid: only k1/k2 0.1 and r/l 0.9 are run, the other panels stay empty on both sides
REPORT_GRID = SweepGrid(30.0, (0.1, 1.0, 10.0), (0.1, 0.5, 0.9), 2.0, 0.05)
# The engine sweep of `compliant-grasp sweep`, with 4 xc values per scan in flight, as on the paper's grid
# (IN_FLIGHT trials over about 1,700 scans); the CLI on a grid this small would keep whole scans in flight.
SWEEP = """
import os, sys
from compliant_grasp.analysis.runs import engine_runner, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import EngineScan, SweepGrid
with ResultStore(sys.argv[1]) as store:
    run_sweep(SweepGrid(30.0, (0.1,), (0.9,), 2.0, 0.05), engine_runner(chunk=4), store,
              stream=open(os.devnull, "w"), only=%r, plan=EngineScan(sys.argv[2]))
""" % (CELLS,)


def _engine_sweep(store, kind) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", SWEEP, str(store), kind], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def _engine_rows(store, where: str = "") -> int:
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=1.0) as db:
            return db.execute(f"SELECT COUNT(*) FROM trials WHERE backend = 'engine' {where}").fetchone()[0]
    except sqlite3.OperationalError:  # not yet created, or locked by a commit
        return 0


def _summary(store_path, kind) -> dict:
    """summary.json's content less what describes the file rather than the result: the time it was generated,
    the store's path and its size in bytes (its rows are part of the result)."""
    with ResultStore(store_path) as store:
        d = collect(store, REPORT_GRID, rerun_overlays=False, engine_scan=EngineScan(kind))
        out = summary_json(d, store, [], (), None, {}, "")
    out.pop("generated")
    out["store"].pop("path")
    out["store"].pop("size_bytes")
    return out


@pytest.fixture(scope="module", params=["single", "multi"])
def stores(request, tmp_path_factory):
    """(clean, resumed) stores: the same analytic rows, the engine's from an uninterrupted sweep and from one
    killed with SIGKILL while it ran, then resumed."""
    kind = request.param
    tmp = tmp_path_factory.mktemp(f"resume-{kind}")
    base = tmp / "base.sqlite"
    with ResultStore(base) as store:
        summary = run_sweep(GRID, analytic_runner(workers=1), store, stream=open(os.devnull, "w"))
    assert summary.trials_run > 0 and summary.errors == 0, summary.line()
    clean, resumed = tmp / "clean.sqlite", tmp / "resumed.sqlite"
    shutil.copy(base, clean)
    shutil.copy(base, resumed)
    first = _engine_sweep(clean, kind)  # the uninterrupted sweep runs beside the one that is killed
    t0 = time.monotonic()
    proc = _engine_sweep(resumed, kind)
    while _engine_rows(resumed, "AND outcome = 'success'") < KILL_AT and proc.poll() is None and time.monotonic() - t0 < 60:
        time.sleep(0.05)
    running = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert running, "the engine sweep ended before it could be killed"
    killed_rows = _engine_rows(resumed)
    assert _engine_sweep(resumed, kind).wait(timeout=120) == 0
    assert first.wait(timeout=120) == 0
    return clean, resumed, killed_rows, kind


def _keys(store) -> set[str]:
    with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
        return {k for (k,) in db.execute("SELECT key FROM trials")}


def test_killed_sweep_resumes_to_the_clean_rows(stores):
    """The kill left trials to run, and the resumed sweep stored exactly the clean sweep's trials (the trials
    its scans read), though other trials ran after the kill than in the clean run."""
    clean, resumed, killed_rows, _ = stores
    assert 0 < killed_rows < _engine_rows(clean)
    assert _keys(resumed) == _keys(clean)


def test_resumed_report_equals_clean(stores):
    clean, resumed, _, kind = stores
    a, b = _summary(clean, kind), _summary(resumed, kind)
    assert a["confusion"]["matched_trials"] > 0
    text = lambda v: json.dumps(v, sort_keys=True, default=str)  # NaN (an empty panel's maximum) equals itself
    assert set(a) == set(b)
    assert [part for part in a if text(a[part]) != text(b[part])] == []


def test_scans_end_at_first_success(stores):
    """Every cut scan holds its xc values down to its first success under the stop reading and none inside it,
    and the sweep stored nothing beyond it (though its whole scans were in flight); a multi-fidelity scan's
    trials come from both speeds, its first success from the certified one."""
    clean, _, _, kind = stores
    plan = EngineScan(kind)
    with ResultStore(clean) as store:
        whole = load_scans(store, "engine", GRID)
        cut = load_scans(store, "engine", GRID, cut=STOP, push_speed=0.1, plan=plan)
    if plan.multi:
        speeds = {t.scenario.push_speed for scan in cut.cells.values() for t in scan.values()}
        assert speeds == {0.1, plan.fast_speed}
        for scan in cut.cells.values():
            last = scan[min(scan)]
            assert last.trial().outcome_under(*STOP)[0] is not Outcome.SUCCESS or last.scenario.push_speed == 0.1
        assert cut.n_trials < _engine_rows(clean)
        return
    assert set(cut.cells) == set(CELLS)
    assert cut.n_trials == whole.n_trials == _engine_rows(clean)
    for cell, scan in cut.cells.items():
        xcs = sorted(scan, reverse=True)
        wins = [x for x in xcs if scan[x].trial().outcome_under(*STOP)[0] is Outcome.SUCCESS]
        if wins:
            assert wins == [xcs[-1]], cell
            assert all(x < xcs[-1] for x in whole.cells[cell] if x not in scan), cell
        else:
            assert scan == whole.cells[cell], cell


# The analytic backend killed with SIGKILL (its whole process group: the sweep and its worker processes) at
# seeded random moments and resumed each time stores exactly the rows of an uninterrupted sweep.
ANALYTIC_SWEEP = ["sweep", "--backend", "analytic", "--phi-step", "15", "--k-ratio", "0.1,10", "--r", "0.5,0.9",
                  "--xc-step", "0.02"]  # 10,864 trials, about 9 s here
CLI = "import sys\nfrom compliant_grasp.analysis.cli.main import main\nsys.exit(main(sys.argv[1:]))\n"
KILLS, KILL_SEED = 3, 15


def _analytic_sweep(store) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", CLI, *ANALYTIC_SWEEP, "--store", str(store)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def _rows_without_times(store, tmp) -> list[list[str]]:
    """The exported CSV's rows, sorted by key, less the row id and the time each was stored."""
    import csv

    out = tmp / f"{store.stem}.csv"
    assert subprocess.run([sys.executable, "-c", CLI, "export", "--store", str(store), "-o", str(out)],
                          capture_output=True).returncode == 0
    header, *rows = list(csv.reader(out.open(newline="")))
    keep = [i for i, name in enumerate(header) if name not in ("id", "created")]
    return sorted([row[i] for i in keep] for row in rows)


def _healthy(store) -> int:
    """PRAGMA integrity_check passes and no key is stored twice; the number of rows."""
    with sqlite3.connect(store) as db:
        assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        assert db.execute("SELECT COUNT(*) - COUNT(DISTINCT key) FROM trials").fetchone()[0] == 0
        return db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]


def test_analytic_sweep_killed_at_random_moments_resumes_to_the_clean_rows(tmp_path):
    import random

    clean, killed = tmp_path / "clean.sqlite", tmp_path / "killed.sqlite"
    t0 = time.monotonic()
    assert _analytic_sweep(clean).wait(timeout=60) == 0
    took = time.monotonic() - t0
    rng, counts = random.Random(KILL_SEED), []
    for _ in range(KILLS):
        proc = _analytic_sweep(killed)
        try:
            proc.wait(timeout=rng.uniform(0.3, 0.8) * took)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        counts.append(_healthy(killed) if killed.exists() else 0)
    total = _healthy(clean)
    assert any(0 < n < total for n in counts), (counts, total)  # some kill landed while rows were being stored
    assert _analytic_sweep(killed).wait(timeout=60) == 0
    assert _healthy(killed) == total
    assert _rows_without_times(killed, tmp_path) == _rows_without_times(clean, tmp_path)
