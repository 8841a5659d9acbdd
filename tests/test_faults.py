"""Faults a user meets: odd store paths and files, unwritable or full outputs, bad inputs.

Every case exits 2 with one line on stderr naming the parameter or path, never a traceback, and leaves
no store behind where there was none and no file changed that was not ours.
"""

import sqlite3
from pathlib import Path

import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.store import ResultStore, StoreError, atomic_output

from fake_backend import fake_trial
from compliant_grasp.models import FingerDesign, GraspObject, Scenario

DESIGN = ["--phi1", "25", "--phi2", "45", "--k-ratio", "0.1"]


def run(argv):
    try:
        return main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def one_line_exit_2(argv, capsys, *words):
    rc = run(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert err and "\n" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


BAD_INPUTS = [
    (["xcmax", *DESIGN, "--r", "1e308"], ["--r", "0.001 <= value <= 4 l"]),
    (["sweep", "--r", "1e308"], ["--r", "0.001 <= value <= 4 l"]),
    (["sweep", "--r", "1e5"], ["--r", "4 l"]),
    (["sweep", "--phi-step", "1e-9"], ["--phi-step", "divides 90"]),
    (["sweep", "--phi-step", "7"], ["--phi-step", "divides 90"]),
    (["sweep", "--xc-step", "1e-12"], ["--xc-step", "0.001 <= value <= 0.5 l"]),
    (["sweep", "--k-ratio", "0.1,abc"], ["--k-ratio", "comma-separated"]),
    (["sweep", "--mu", "inf"], ["--mu", "0 <= value <= 10"]),
    (["bench", "--what", "analytic", "--workers", "-1"], ["--workers", "1 <= n <= 256"]),
    (["report", "--phi-step", "90"], ["--phi-step", "multiple of 5"]),
    (["trial", *DESIGN, "--r", "1e308", "--xc", "0"], ["--r", "4 l"]),
    (["trial", "--phi1", "-inf", "--phi2", "45", "--r", "0.9", "--xc", "0"], ["--phi1", "-inf"]),
    (["trial", *DESIGN, "--r", "0.9", "--xc", "0", "--closure", "beta_min=abc"], ["--closure", "beta_min=abc", "0 <= B <= 90"]),
    (["trial", *DESIGN, "--r", "0.9", "--xc", "1e9"], ["--xc", "-10 <= value <= 10 l"]),
    (["sensitivity", "--setting", "nosuch"], ["--setting", "nosuch", "baseline"]),
    (["render", "--phi1", "25", "--phi2", "45", "--r", "0.9", "--xc", "0", "-o", "x.gif", "--seconds", "1e9"],
     ["--seconds", "60 s"]),
]


@pytest.mark.parametrize("argv, words", BAD_INPUTS, ids=[" ".join(a[:3]) + " " + a[-1] for a, _ in BAD_INPUTS])
def test_bad_input_exits_2_with_one_line_before_any_work(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one_line_exit_2(argv, capsys, *words)
    assert not any(tmp_path.iterdir()), "a refused command wrote something"


def _store_with_rows(path):
    with ResultStore(path) as store:
        store.put([fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, x / 10), Scenario()) for x in range(5)])


def _odd_stores(tmp: Path) -> dict:
    (tmp / "folder").mkdir()
    (tmp / "notes.txt").write_text("not a database\n")
    _store_with_rows(tmp / "good.sqlite")
    data = (tmp / "good.sqlite").read_bytes()
    (tmp / "truncated.sqlite").write_bytes(data[: len(data) // 3] + b"\0" * 7)
    with sqlite3.connect(tmp / "foreign.sqlite") as db:
        db.execute("CREATE TABLE songs (title TEXT)")
        db.execute("INSERT INTO songs VALUES ('x')")
    with sqlite3.connect(tmp / "old.sqlite") as db:  # schema 3: no link1_policy column
        db.execute("CREATE TABLE trials (id INTEGER PRIMARY KEY, key TEXT)")
        db.execute("CREATE TABLE texts (id INTEGER PRIMARY KEY, text TEXT)")
    with sqlite3.connect(tmp / "newer.sqlite") as db:
        db.execute("CREATE TABLE trials (id INTEGER PRIMARY KEY)")
        db.execute("PRAGMA user_version = 99")
    return {"": ["--store ''"], "folder": ["is a directory"], "notes.txt": ["not an SQLite database"],
            "truncated.sqlite": ["truncated.sqlite"], "foreign.sqlite": ["without a trials table", "refused"],
            "old.sqlite": ["store schema older than 4", "no column", "this version reads 4"],
            "newer.sqlite": ["store schema 99, this version reads 4"], "/proc/cg.sqlite": ["/proc/cg.sqlite"],
            "notes.txt/s.sqlite": ["notes.txt/s.sqlite"]}


@pytest.mark.parametrize("command", ["export", "report", "sweep"])
def test_odd_stores_are_refused_with_one_line_and_left_unchanged(command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cases = _odd_stores(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    extra = {"export": ["-o", tmp_path / "out.csv"], "report": ["-o", tmp_path / "rep"],
             "sweep": ["--backend", "analytic", "--phi-step", "45", "--k-ratio", "1", "--r", "0.5",
                       "--xc-step", "0.5"]}[command]
    for name, words in cases.items():
        store = name if name.startswith("/") or not name else str(tmp_path / name)
        one_line_exit_2([command, "--store", store, *extra], capsys, *words)
    assert {p: p.read_bytes() for p in before} == before  # SQLite's own -shm beside a WAL file aside
    assert not (tmp_path / "out.csv").exists() and not (tmp_path / "rep").exists()


@pytest.mark.parametrize("command", ["export", "report"])
def test_read_commands_never_create_a_store(command, tmp_path, capsys):
    missing = tmp_path / "typo" / "results.sqlite"
    one_line_exit_2([command, "--store", missing, "-o", tmp_path / "out"], capsys, "no result store there")
    assert not (tmp_path / "typo").exists() and not (tmp_path / "out").exists()


def test_export_reads_a_store_without_changing_it(tmp_path, capsys):
    store = tmp_path / "good.sqlite"
    _store_with_rows(store)
    for side in ("-wal", "-shm"):
        Path(str(store) + side).unlink(missing_ok=True)
    store.chmod(0o444)
    data = store.read_bytes()
    assert run(["export", "--store", store, "-o", tmp_path / "t.csv"]) == 0
    assert "5 rows exported" in capsys.readouterr().err
    assert len((tmp_path / "t.csv").read_text().splitlines()) == 6
    assert store.read_bytes() == data


def test_a_full_output_exits_2_and_leaves_no_partial_file(tmp_path, capsys):
    store = tmp_path / "good.sqlite"
    _store_with_rows(store)
    if Path("/dev/full").exists():
        one_line_exit_2(["export", "--store", store, "-o", "/dev/full"], capsys, "/dev/full", "No space left")
    one_line_exit_2(["export", "--store", store, "-o", tmp_path / "no" / "such" / "t.csv"], capsys, "t.csv")
    target = tmp_path / "kept.txt"
    target.write_text("earlier")
    with pytest.raises(OSError):
        with atomic_output(target) as f:
            f.write("half")
            raise OSError(28, "No space left on device")
    assert target.read_text() == "earlier"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".kept")]  # no temporary file left


def test_report_output_that_is_a_file_is_refused(tmp_path, capsys):
    store = tmp_path / "good.sqlite"
    _store_with_rows(store)
    (tmp_path / "taken").write_text("x")
    one_line_exit_2(["report", "--store", store, "-o", tmp_path / "taken"], capsys, "taken", "not a folder")
    assert (tmp_path / "taken").read_text() == "x"


def test_the_python_api_raises_store_error_for_odd_paths(tmp_path):
    with pytest.raises(StoreError, match="not a path"):
        ResultStore("")
    with pytest.raises(StoreError, match="no result store"):
        ResultStore(tmp_path / "absent.sqlite", readonly=True)
    assert not (tmp_path / "absent.sqlite").exists()
