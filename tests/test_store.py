"""The result store: round trip, unique keys, resume after a real kill -9, no duplicates."""

import json
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from compliant_grasp.models import (
    ClosureReading, EngineOptions, FingerDesign, FingersOption, GraspObject, Link1Policy, Scenario, SweepGrid,
)
from compliant_grasp.analysis.store import ResultStore, pack_path, trial_key, unpack_path
from compliant_grasp.analysis.runs import run_sweep

from fake_backend import fake_runner, fake_trial

TESTS = Path(__file__).parent
TINY = SweepGrid(phi_step_deg=45.0, k_ratios=(0.1, 1.0), radii=(0.5,), xc_step=0.05)


def _table(path):
    """Every row's content, independent of insertion order (ids and timestamps left out)."""
    with sqlite3.connect(path) as db:
        cur = db.execute("SELECT * FROM trials ORDER BY key")
        names = [d[0] for d in cur.description]
        return [tuple(v for n, v in zip(names, row) if n not in ("id", "created")) for row in cur]


def test_round_trip_keeps_fingers_and_reclassifies(tmp_path):
    t = fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, 0.1), Scenario())
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert store.put([t]) == 1
        back = store.find("fake", t.design, t.obj, t.scenario)
    assert back.design == t.design and back.obj == t.obj and back.scenario == t.scenario
    for a, b in ((t.right, back.right), (t.left, back.left)):
        assert (a.ending, a.first_contact, a.contacts) == (b.ending, b.first_contact, b.contacts)
        assert b.travel == pytest.approx(a.travel, abs=1e-12)
    for reading in (ClosureReading(None), ClosureReading(90.0), ClosureReading(40.0)):
        for fingers in FingersOption:
            assert back.trial().outcome_under(reading, fingers) == t.outcome_under(reading, fingers)


def test_decimated_path_answers_state_at_exactly():
    t = fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, 0.1), Scenario())
    full = t.right.path
    small = unpack_path(pack_path(full, max_points=8))
    assert len(small) <= 8 and len(full) > 8
    for y in np.linspace(-0.1, 0.4, 201):
        assert small.state_at(y) is full.state_at(y)
    # float16 storage: angles (|th| < 2 rad) to half a float16 spacing, 1e-3 rad
    i = np.searchsorted(full.y, small.y)
    np.testing.assert_allclose(small.th1, full.th1[i], atol=1e-3)


def test_key_changes_with_every_parameter_and_option():
    d, o, s = FingerDesign(25, 45, 0.1), GraspObject(0.9, 0.4), Scenario()
    base = trial_key("engine", d, o, s, EngineOptions().as_dict(), "0.1.0")
    variants = [
        trial_key("analytic", d, o, s, EngineOptions().as_dict(), "0.1.0"),
        trial_key("engine", d.replace(k_ratio=1.0), o, s, EngineOptions().as_dict(), "0.1.0"),
        trial_key("engine", d, o.replace(xc=0.41), s, EngineOptions().as_dict(), "0.1.0"),
        trial_key("engine", d, o, s.replace(link1_policy=Link1Policy.ACTUATE), EngineOptions().as_dict(), "0.1.0"),
        trial_key("engine", d, o, s.replace(mu=1.0), EngineOptions().as_dict(), "0.1.0"),
        trial_key("engine", d, o, s, EngineOptions(timestep=0.001).as_dict(), "0.1.0"),
        trial_key("engine", d, o, s, EngineOptions(noslip_iterations=5).as_dict(), "0.1.0"),
        trial_key("engine", d, o, s, EngineOptions().as_dict(), "0.2.0"),
    ]
    assert base not in variants and len(set(variants)) == len(variants)
    assert base == trial_key("engine", d, o, s, EngineOptions().as_dict(), "0.1.0")


def test_rerun_skips_everything_and_changed_option_misses_the_cache(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultStore(path) as store:
        first = run_sweep(TINY, fake_runner(options={"step": 1e-3}), store, stream=open("/dev/null", "w"))
        n = store.count()
        again = run_sweep(TINY, fake_runner(options={"step": 1e-3}), store, stream=open("/dev/null", "w"))
        changed = run_sweep(TINY, fake_runner(options={"step": 5e-4}), store, stream=open("/dev/null", "w"))
        assert store.count() == 2 * n
    assert first.trials_run == n > 0 and first.skipped_stored == 0
    assert again.trials_run == 0 and again.skipped_stored == n
    assert changed.trials_run == n and changed.skipped_stored == 0


def test_chunked_scan_stops_at_the_first_success_of_its_stop_reading(tmp_path):
    grid = SweepGrid(phi_step_deg=90.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.01)
    with ResultStore(tmp_path / "s.sqlite") as store:
        whole = run_sweep(grid, fake_runner(name="a"), store, stream=open("/dev/null", "w"))
        chunked = run_sweep(grid, fake_runner(name="b", chunk=4, stop=(ClosureReading(90.0), FingersOption.COMMON_STOP)),
                            store, stream=open("/dev/null", "w"))
        rows_a = {(t.design, t.obj.xc): t for t in store.trials("a")}
        rows_b = {(t.design, t.obj.xc): t for t in store.trials("b")}
    assert chunked.trials_run < whole.trials_run
    for (design, xc), t in rows_b.items():
        assert rows_a[(design, xc)].trial().outcome_under(ClosureReading(90.0), FingersOption.COMMON_STOP) == \
            t.trial().outcome_under(ClosureReading(90.0), FingersOption.COMMON_STOP)
    # every design's scan stops within one chunk past its first equator success
    for design in {d for d, _ in rows_b}:
        xcs = sorted((xc for d, xc in rows_b if d == design), reverse=True)
        outs = [rows_b[(design, x)].trial().outcome_under(ClosureReading(90.0), FingersOption.COMMON_STOP)[0]
                for x in xcs]
        first = [o.value for o in outs].index("success")
        assert len(xcs) - first <= 4


def test_actuate_sweep_reuses_push_trials_without_link1_contact(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        push = run_sweep(TINY, fake_runner(), store, stream=open("/dev/null", "w"))
        act = run_sweep(TINY, fake_runner(), store, Scenario(link1_policy="actuate"), stream=open("/dev/null", "w"))
    # the fake marks actuate two-point trials as link-1 first contacts, so those must run, the rest reuse push
    assert act.reused_push > 0 and act.trials_run > 0
    assert act.reused_push + act.trials_run == push.trials_run


SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from compliant_grasp.models import SweepGrid
    from compliant_grasp.analysis.store import ResultStore
    from compliant_grasp.analysis.runs import run_sweep
    from fake_backend import fake_runner
    grid = SweepGrid(phi_step_deg=45.0, k_ratios=(0.1, 1.0), radii=(0.5,), xc_step=0.05)
    with ResultStore(sys.argv[1]) as store:
        s = run_sweep(grid, fake_runner(options={{"o": 1}}, delay=float(sys.argv[2])), store, every_s=1e9)
    print(s.trials_run, s.skipped_stored)
""")


def test_resume_after_kill_9_gives_the_uninterrupted_table(tmp_path):
    script = tmp_path / "sweep.py"
    script.write_text(SCRIPT.format(tests=str(TESTS)))
    clean, killed = tmp_path / "clean.sqlite", tmp_path / "killed.sqlite"
    subprocess.run([sys.executable, script, clean, "0"], check=True, capture_output=True)
    proc = subprocess.Popen([sys.executable, script, killed, "0.01"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        time.sleep(0.05)
        if killed.exists():
            try:
                with sqlite3.connect(killed) as db:
                    if db.execute("SELECT COUNT(*) FROM trials").fetchone()[0] >= 10:
                        break
            except sqlite3.OperationalError:
                pass
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = len(_table(killed))
    total = len(_table(clean))
    assert 10 <= partial < total
    out = subprocess.run([sys.executable, script, killed, "0"], check=True, capture_output=True, text=True)
    run, skipped = map(int, out.stdout.split())
    assert skipped == partial and run == total - partial
    assert _table(killed) == _table(clean)
    with sqlite3.connect(killed) as db:
        assert db.execute("SELECT COUNT(*) - COUNT(DISTINCT key) FROM trials").fetchone()[0] == 0


def test_export_csv_has_a_row_per_trial(tmp_path):
    import csv
    import io

    with ResultStore(tmp_path / "s.sqlite") as store:
        run_sweep(TINY, fake_runner(), store, stream=open("/dev/null", "w"))
        buf = io.StringIO()
        n = store.export_csv(buf)
        assert n == store.count()
    rows = list(csv.DictReader(io.StringIO(buf.getvalue())))
    assert len(rows) == n and "right_path" not in rows[0] and rows[0]["backend"] == "fake"
    assert {r["outcome"] for r in rows} <= {"success", "released", "no_contact", "deflection_limit"}


def test_large_forces_survive_packing():
    t = fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, 0.1), Scenario())
    p = t.right.path
    big = type(p)(p.y, p.th1, p.th2, p.state, p.px, p.py, p.fn * 1e6, p.ft * 1e6)
    back = unpack_path(pack_path(big))
    assert np.all(np.isfinite(back.fn)) and back.fn.max() == pytest.approx(1e6, rel=1e-6)


def _slow_square(chunk):
    if 13 in chunk:
        time.sleep(60)
    return [x * x for x in chunk]


def test_guarded_map_survives_a_hanging_item():
    from compliant_grasp.analysis.runs import guarded_map

    chunks = [list(range(i, i + 4)) for i in range(0, 20, 4)]
    out = sorted(x for part in guarded_map(_slow_square, chunks, 2, 1.0, lambda item: -item, item_timeout_s=1.0)
                 for x in part)
    assert out == sorted([x * x for x in range(20) if x != 13] + [-13])
    # items judged not worth retrying after a timeout (e.g. the rest of a hung scan) are reported, not run
    out = sorted(x for part in guarded_map(_slow_square, chunks, 2, 1.0, lambda item: -item, item_timeout_s=1.0,
                                           skip=lambda item: item in (12, 14)) for x in part)
    assert out == sorted([x * x for x in range(20) if x not in (12, 13, 14)] + [-12, -13, -14])


def test_each_backend_version_hashes_existing_source_of_its_own():
    """Rows and caches are keyed by the source they depend on, which each backend names itself: every
    listed path exists, the engine's excludes its bench and convergence study, the convergence cache
    follows the study's module too, and an edit to any listed file changes the version."""
    from compliant_grasp import sim
    from compliant_grasp.analysis import solver
    from compliant_grasp.analysis.store.versions import version_of
    from compliant_grasp.models import package_version, source_version
    from compliant_grasp.sim import convergence

    assert all(p.is_file() for p in sim.RESULT_SOURCES)
    assert {p.name for p in sim.RESULT_SOURCES}.isdisjoint({"bench.py", "convergence.py"})
    versions = {b: version_of(b) for b in ("engine", "analytic", "convergence")}
    assert versions == {"engine": sim.code_version(), "analytic": solver.code_version(),
                        "convergence": convergence.code_version()}
    assert len(set(versions.values())) == 3
    assert all(v.startswith(package_version() + "+") for v in versions.values())
    assert version_of("a test backend") == source_version()


def test_a_source_edit_changes_the_version(tmp_path):
    f = tmp_path / "part.py"
    f.write_text("X = 1\n")
    from compliant_grasp.models import source_version

    before = source_version([tmp_path])
    f.write_text("X = 2\n")
    assert source_version([tmp_path]) != before


@pytest.mark.parametrize("chunk", [None, 2], ids=["whole scans", "streaming"])
def test_a_sweep_keeps_no_committed_trial_in_memory(tmp_path, chunk):
    """A full-grid sweep must not grow with its results: once committed, a trial (and its path) is freed."""
    import gc
    import weakref

    from compliant_grasp.analysis.runs import Runner

    made, alive_late = [], []

    def run(specs):
        for d, o, s in specs:
            if len(made) % 5 == 4:
                gc.collect()
                alive_late.append(sum(ref() is not None for ref in made[:-2]))  # all but the last two are committed
            t = fake_trial(d, o, s, "fake")
            made.append(weakref.ref(t))
            yield [t]

    with ResultStore(tmp_path / "s.sqlite") as store:
        summary = run_sweep(TINY, Runner("fake", None, run, chunk), store, stream=open("/dev/null", "w"), commit_s=0.0)
    assert summary.trials_run == len(made) > 10
    assert max(alive_late) == 0


WRITER = textwrap.dedent("""
    import dataclasses, sys, time
    sys.path.insert(0, {tests!r})
    from compliant_grasp.models import FingerDesign, GraspObject, Scenario
    from compliant_grasp.analysis.store import ResultStore
    from fake_backend import fake_trial
    proc, first, last = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    time.sleep(float(sys.argv[5]))
    with ResultStore(sys.argv[1]) as store:
        for i in range(first, last):
            t = fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, i / 100), Scenario())
            # a text shared by both writers for every trial, and one that only this writer writes
            right = dataclasses.replace(t.right, message=f"right {{i}}")
            left = dataclasses.replace(t.left, message=f"left {{i}} by {{proc}}")
            store.put([dataclasses.replace(t, right=right, left=left)], options={{"writer": proc}})
""")


@pytest.mark.parametrize("order", [("A", "B"), ("B", "A")])
def test_two_processes_writing_one_store_keep_every_text_right(tmp_path, order):
    """Two real processes put overlapping trials (one row per transaction) into one store at once: every
    row's message and options text is the one its writer gave it, and every text id resolves."""
    script = tmp_path / "writer.py"
    script.write_text(WRITER.format(tests=str(TESTS)))
    path = tmp_path / "shared.sqlite"
    ranges = {"A": (0, 60), "B": (30, 90)}
    procs = [subprocess.Popen([sys.executable, script, path, w, *map(str, ranges[w]), str(0.3 * n)],
                              stderr=subprocess.PIPE, text=True) for n, w in enumerate(order)]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    with sqlite3.connect(path) as db:
        rows = db.execute("SELECT xc, options, right_message, left_message, message FROM trials_readable").fetchall()
        dangling = db.execute("SELECT COUNT(*) FROM trials WHERE options NOT IN (SELECT id FROM texts) "
                              "OR right_message NOT IN (SELECT id FROM texts)").fetchone()[0]
    assert dangling == 0
    assert len(rows) == 120
    for xc, options, right, left, message in rows:
        writer = json.loads(options)["writer"]
        i = round(xc * 100)
        assert ranges[writer][0] <= i < ranges[writer][1]
        assert right == f"right {i}" and left == f"left {i} by {writer}"
        assert message == f"right: right {i}; left: left {i} by {writer}"
    with ResultStore(path, readonly=True) as store:
        back = store.trials()
    assert {(t.options, t.right.message, t.left.message) for t in back} == {
        (options, right, left) for _, options, right, left, _ in rows}
