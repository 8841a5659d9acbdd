"""Ctrl-C and kill -9 on a running command, as a user at a terminal does them.

A Ctrl-C (SIGINT to the whole process group) ends any command with one line
saying what was kept and how to resume, exit 130, no traceback from it or its
pool workers, no worker left, and no partial output. After a kill -9 of a
sweep's main process its workers end within a second, quietly, and the store
stays sound.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

SWEEP = ["sweep", "--backend", "analytic", "--phi-step", "5", "--k-ratio", "1", "--r", "0.5", "--xc-step", "0.05"]
CLI = [sys.executable, "-m", "compliant_grasp.analysis.cli"]


def _start(argv, cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([*CLI, *map(str, argv)], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=env)


def _children(pid: int) -> set[int]:
    """The process ids of pid's children (Linux /proc)."""
    out = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        text = (task / "children").read_text() if (task / "children").exists() else ""
        out |= {int(c) for c in text.split()}
    return out


def _alive(pid: int) -> bool:
    """Running (a zombie waiting for a reaper counts as gone: it runs nothing and writes nothing)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state not in ("Z", "X")


def _wait_for(condition, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def _rows(store: Path) -> int:
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    except sqlite3.Error:
        return 0


def _sweep_with_workers(tmp_path: Path) -> tuple[subprocess.Popen, set[int]]:
    proc = _start([*SWEEP, "--store", tmp_path / "s.sqlite"], tmp_path)
    store = tmp_path / "s.sqlite"
    if not _wait_for(lambda: (_rows(store) > 0 and _children(proc.pid)) or proc.poll() is not None, 120):
        proc.kill()
        pytest.fail("the sweep stored nothing within 120 s")
    workers = _children(proc.pid)
    assert proc.poll() is None and workers, "the sweep ended before it could be interrupted"
    return proc, workers


def test_ctrl_c_in_a_sweep_exits_130_with_one_line_and_leaves_no_worker(tmp_path):
    proc, workers = _sweep_with_workers(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole foreground group
    out, err = proc.communicate(timeout=60)
    lines = [ln for ln in err.splitlines() if "interrupted" in ln or "Traceback" in ln or "Error" in ln]
    assert proc.returncode == 130, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "kept in" in lines[0] and "rerun the same command to resume" in lines[0], err
    assert _wait_for(lambda: not any(_alive(w) for w in workers), 5), "a pool worker outlived the interrupt"
    with sqlite3.connect(tmp_path / "s.sqlite") as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_kill_9_of_a_sweep_ends_its_workers_quietly(tmp_path):
    proc, workers = _sweep_with_workers(tmp_path)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert _wait_for(lambda: not any(_alive(w) for w in workers), 1.0), "orphaned pool workers still run"
    time.sleep(0.3)
    err = proc.stderr.read()
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    with sqlite3.connect(tmp_path / "s.sqlite") as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def _loading_our_modules(pid: int) -> bool:
    """numpy is mapped: the interpreter has started and the command's modules are loading (a SIGINT during
    Python's own start-up, before any code of ours runs, is the interpreter's to report)."""
    try:
        return "_multiarray_umath" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.parametrize("delay_s", [0.0, 0.5, 2.0])
def test_ctrl_c_at_any_moment_of_an_export_exits_130_with_one_line_and_no_file(tmp_path, delay_s):
    from compliant_grasp.analysis.store import ResultStore
    from compliant_grasp.models import FingerDesign, GraspObject, Scenario

    from fake_backend import fake_trial

    with ResultStore(tmp_path / "s.sqlite") as store:
        store.put([fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, x / 10), Scenario()) for x in range(5)])
    proc = _start(["export", "--store", tmp_path / "s.sqlite", "-o", tmp_path / "t.csv"], tmp_path)
    _wait_for(lambda: _loading_our_modules(proc.pid) or proc.poll() is not None, 60)
    time.sleep(delay_s)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, err
    if "rows exported" in err:  # it finished first (the signal then ends the interpreter): the whole file is there
        assert proc.returncode in (0, -signal.SIGINT, 130), err
        assert len((tmp_path / "t.csv").read_text().splitlines()) == 6
        return
    assert proc.returncode == 130, err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err, err
    assert not (tmp_path / "t.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".t.csv")], "a partial file was left"


def test_export_into_a_closed_pipe_ends_quietly(tmp_path):
    from compliant_grasp.analysis.store import ResultStore
    from compliant_grasp.models import FingerDesign, GraspObject, Scenario

    from fake_backend import fake_trial

    with ResultStore(tmp_path / "s.sqlite") as store:
        store.put([fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, x / 100), Scenario()) for x in range(300)])
    done = subprocess.run(f"{' '.join(CLI)} export --store {tmp_path / 's.sqlite'} | head -1", shell=True,
                          capture_output=True, text=True, timeout=120)
    assert done.stdout.startswith("id,key,backend")
    assert done.stderr == "", done.stderr
