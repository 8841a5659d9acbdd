"""The fault battery: each case a command a user types, its expected exit status and a fragment of its line.

Every refused case exits 2 with one line on stderr and no traceback, before
any work, and writes nothing; the store cases run on a damaged, a locked, a
half-made and an older store. Grids are tiny (phi step 45, xc step 0.5, one
r/l and k1/k2), so the table runs in seconds.
"""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.store import ResultStore, opening
from compliant_grasp.models import EngineOptions, EngineScan, FingerDesign, GraspObject, Scenario, SweepGrid

from fake_backend import fake_trial

DESIGN = ["--phi1", "25", "--phi2", "45", "--k-ratio", "1", "--r", "0.5"]
TINY = ["--phi-step", "45", "--xc-step", "0.5", "--r", "0.5", "--k-ratio", "1"]
SWEEP = ["sweep", "--backend", "analytic", *TINY]

# (id, argv with {good}/{damaged}/{tmp} placeholders, expected exit status, fragments of the one stderr line)
CASES = [
    ("sweep r tiny", ["sweep", "--r", "1e-300"], 2, ["--r", "0.001 <= value <= 4 l"]),
    ("trial r tiny", ["trial", *DESIGN[:6], "--r", "1e-300", "--xc", "0"], 2, ["--r", "0.001 <= value"]),
    ("xcmax r tiny", ["xcmax", *DESIGN[:6], "--r", "1e-300"], 2, ["--r", "0.001 <= value"]),
    ("fast speed tiny", ["sweep", "--engine-scan", "multi", "--fast-speed", "1e-300"], 2,
     ["--fast-speed", "0.01 <= value <= 2 l/s"]),
    ("bench fast speed tiny", ["bench", "--what", "scan", "--fast-speed", "1e-300"], 2, ["--fast-speed"]),
    ("speeds tiny", ["convergence", "--grid-step", "45", "--speeds", "0.2,1e-300"], 2, ["--speeds", "0.001"]),
    ("timesteps tiny", ["convergence", "--grid-step", "45", "--timesteps", "1e-300"], 2, ["--timesteps", "1e-06"]),
    ("empty r item", ["sweep", "--r", "0.1,,1"], 2, ["--r", "empty item"]),
    ("empty k item", ["sweep", "--k-ratio", "1,,10"], 2, ["--k-ratio", "empty item"]),
    ("trailing comma", ["sweep", "--r", "0.5,"], 2, ["--r", "empty item"]),
    ("empty mu item", ["study", "friction", "--mu", "0.5,,1"], 2, ["--mu", "empty item"]),
    ("empty speeds item", ["convergence", "--grid-step", "45", "--speeds", "0.2,,0.1"], 2, ["--speeds", "empty item"]),
    ("width with mu", ["study", "width", "--mu", "0.5"], 2, ["--mu is not used", "mu = 2"]),
    ("speeds without grid step", ["convergence", "--speeds", "0.2,0.1"], 2, ["--speeds is not used", "--grid-step"]),
    ("timesteps without grid step", ["convergence", "--timesteps", "0.001"], 2, ["--timesteps is not used"]),
    ("store dir without grid step", ["convergence", "--store-dir", "{tmp}/c"], 2, ["--store-dir is not used"]),
    ("levels with grid step", ["convergence", "--grid-step", "45", "--levels", "3"], 2, ["--levels is not used"]),
    ("plot with grid step", ["convergence", "--grid-step", "45", "-o", "{tmp}/c.png"], 2, ["-o is not used"]),
    ("gallery with a design", ["render", "--gallery", "--phi1", "25", "-o", "{tmp}/g"], 2, ["--phi1 is not used"]),
    ("bench engine with grid", ["bench", "--what", "engine", "--phi-step", "45"], 2, ["--phi-step is not used"]),
    ("bench analytic fast speed", ["bench", "--what", "analytic", "--fast-speed", "0.4"], 2, ["--fast-speed is not used"]),
    ("bench engine with workers", ["bench", "--what", "engine", "--workers", "2"], 2, ["--workers is not used"]),
    ("analytic with engine scan", [*SWEEP, "--engine-scan", "multi"], 2, ["--engine-scan is not used"]),
    ("single with fast speed", ["sweep", "--backend", "engine", "--fast-speed", "0.5"], 2, ["--fast-speed is not used"]),
    ("local with ray cpus", ["sweep", "--ray-cpus", "2"], 2, ["--ray-cpus is not used"]),
    ("phi step 90", ["sweep", "--phi-step", "90"], 2, ["--phi-step", "2 or more parts"]),
    ("report -o empty", ["report", "--store", "{good}", "-o", ""], 2, ["-o ''", "not a path"]),
    ("export -o empty", ["export", "--store", "{good}", "-o", ""], 2, ["-o ''", "not a path"]),
    ("model -o empty", ["model", *DESIGN, "--xc", "0", "-o", ""], 2, ["-o ''"]),
    ("samples xml dir empty", ["samples", "--xml-dir", ""], 2, ["--xml-dir ''"]),
    ("optimum -o proc", ["optimum", "--no-engine", "--k-ratio", "1", "--r", "0.5", "--grid-step", "30",
                         "-o", "/proc/x.json"], 2, ["-o /proc/x.json", "cannot be written"]),
    ("study -o proc", ["study", "width", "-o", "/proc/x.json"], 2, ["-o /proc/x.json"]),
    ("sensitivity -o proc", ["sensitivity", "-o", "/proc/x.json"], 2, ["-o /proc/x.json"]),
    ("render -o proc", ["render", *DESIGN, "--xc", "0", "-o", "/proc/x.gif"], 2, ["-o /proc/x.gif"]),
    ("model -o proc", ["model", *DESIGN, "--xc", "0", "-o", "/proc/x.xml"], 2, ["-o /proc/x.xml"]),
    ("report -o proc", ["report", "--store", "{good}", "-o", "/proc/rep"], 2, ["-o /proc/rep"]),
    ("validate -o proc", ["validate", "--quick", "--store", "{tmp}/v.sqlite", "-o", "/proc/rep"], 2, ["-o /proc/rep"]),
    ("export -o folder", ["export", "--store", "{good}", "-o", "{tmp}"], 2, ["is a folder"]),
    ("sweep damaged", [*SWEEP, "--store", "{damaged}"], 2, ["damaged", "quick_check"]),
    ("report damaged", ["report", "--store", "{damaged}", "-o", "{tmp}/rep"], 2, ["damaged"]),
    ("export damaged", ["export", "--store", "{damaged}", "-o", "{tmp}/t.csv"], 2, ["damaged"]),
    ("close with mu", ["study", "close", "--mu", "0.5", "--store", "{good}"], 2, ["--mu is not used"]),
    ("close without grasps", ["study", "close", "--store", "{good}"], 2, ["holds no engine grasp test"]),
    ("close damaged", ["study", "close", "--store", "{damaged}"], 2, ["damaged"]),
    ("close no store", ["study", "close", "--store", "{tmp}/none.sqlite"], 2, ["no result store there"]),
]


def _run(argv) -> int:
    try:
        return main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def _store_with_rows(path: Path, n: int = 5) -> Path:
    with ResultStore(path) as store:
        store.put([fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, x / 1000), Scenario()) for x in range(n)])
    for side in ("-wal", "-shm"):
        Path(str(path) + side).unlink(missing_ok=True)
    return path


def _damaged(path: Path) -> Path:
    """A store with a page overwritten in its middle, as the issue's reproduction does at byte 81920."""
    _store_with_rows(path, 400)
    with sqlite3.connect(path) as db:  # fold the WAL into the file, so the damage hits the rows' pages
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    size = path.stat().st_size
    assert size > 90_000, size
    with open(path, "r+b") as f:
        f.seek(81920)
        f.write(b"\xde\xad\xbe\xef" * 1024)
    return path


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("battery")
    return {"good": _store_with_rows(tmp / "good.sqlite"), "damaged": _damaged(tmp / "damaged.sqlite")}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_battery(case, stores, tmp_path, capsys, monkeypatch):
    _, argv, rc, words = case
    monkeypatch.chdir(tmp_path)
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    fill = {"good": stores["good"], "damaged": stores["damaged"], "tmp": tmp_path}
    got = _run([a.format(**fill) for a in argv])
    err = capsys.readouterr().err.strip()
    assert got == rc, err
    assert err and "\n" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before, "a refused command wrote something"


def test_a_locked_store_waits_the_stated_time_then_exits_2(tmp_path, capsys, monkeypatch):
    store = _store_with_rows(tmp_path / "s.sqlite")
    monkeypatch.setattr(opening, "LOCK_WAIT_S", 0.3)
    holder = sqlite3.connect(store, isolation_level=None)
    holder.execute("BEGIN IMMEDIATE")  # another writer, holding the lock (the issue held it 40 s in sqlite3)
    try:
        rc = _run([*SWEEP, "--store", store])
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "Traceback" not in err, err
    assert "locked by another writer for more than 0.3 s" in err and str(store) in err, err
    assert _run([*SWEEP, "--store", store]) == 0  # released: the same command goes on


def test_a_lock_taken_during_the_sweep_ends_it_with_one_line(tmp_path, capsys, monkeypatch):
    """The lock is free at the start, then another writer holds it when the sweep commits its trials."""
    from compliant_grasp.analysis.store import result_store

    store = tmp_path / "s.sqlite"
    monkeypatch.setattr(opening, "LOCK_WAIT_S", 0.3)
    real_put = result_store.ResultStore.put

    def put_while_locked(self, results, options=None):
        holder = sqlite3.connect(self.path, isolation_level=None)
        holder.execute("BEGIN IMMEDIATE")
        try:
            return real_put(self, results, options)
        finally:
            holder.execute("ROLLBACK")
            holder.close()

    monkeypatch.setattr(result_store.ResultStore, "put", put_while_locked)
    rc = _run([*SWEEP, "--store", store])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "Traceback" not in "\n".join(err), err
    assert "locked by another writer for more than 0.3 s" in err[-1], err


def test_a_half_made_store_is_completed_not_refused(tmp_path, capsys):
    """A creation cut short after the trials table (a full disk) leaves an empty store that a rerun completes."""
    from compliant_grasp.analysis.store.result_store import _schema_sql

    store = tmp_path / "s.sqlite"
    with sqlite3.connect(store) as db:
        db.execute(_schema_sql().split(";")[0])  # CREATE TABLE trials only
    assert _run([*SWEEP, "--store", store]) == 0, capsys.readouterr().err
    err = capsys.readouterr().err
    assert "creation never finished" in err and "Traceback" not in err, err
    with ResultStore(store, readonly=True) as s:
        assert s.count() > 0


def test_a_full_disk_during_creation_leaves_no_schema(tmp_path):
    """Creation is one transaction: where it fails, the file holds no half-made schema."""
    from compliant_grasp.analysis.store import StoreError, creation

    db = sqlite3.connect(tmp_path / "s.sqlite")
    with pytest.raises(StoreError, match="a rerun creates it"):
        creation.create(db, "s.sqlite", "CREATE TABLE trials (id INTEGER);\nCREATE TABLE trials (id INTEGER);", 4)
    assert db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0] == 0
    assert db.execute("PRAGMA user_version").fetchone()[0] == 0


def test_a_store_missing_a_column_is_migrated_with_a_note(tmp_path, capsys):
    store = _store_with_rows(tmp_path / "s.sqlite")
    with sqlite3.connect(store) as db:
        db.execute("DROP VIEW trials_readable")  # a schema-4 store made before the snaps columns existed
        db.execute("ALTER TABLE trials DROP COLUMN left_snaps")
        db.execute("CREATE VIEW trials_readable AS SELECT * FROM trials")
    assert _run([*SWEEP, "--store", store]) == 0
    err = capsys.readouterr().err
    assert "adds the column(s) left_snaps" in err and "Traceback" not in err, err


def test_the_report_labels_the_grid_the_store_holds(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    assert _run([*SWEEP, "--store", store]) == 0
    assert _run(["report", "--store", store, "-o", tmp_path / "rep"]) == 0
    grid = json.loads((tmp_path / "rep" / "summary.json").read_text())["grid"]
    assert "phi step 45 deg, xc step 0.5" in grid and "paper's full grid" not in grid, grid
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "phi step 45 deg, xc step 0.5" in page and "not the paper" in page
    assert _run(["sweep", "--backend", "analytic", "--phi-step", "45", "--xc-step", "0.25", "--r", "0.9",
                 "--k-ratio", "1", "--store", store]) == 0
    assert _run(["report", "--store", store, "-o", tmp_path / "rep"]) == 0
    grid = json.loads((tmp_path / "rep" / "summary.json").read_text())["grid"]
    assert grid.startswith("several grids in the store") and "xc step 0.25" in grid and "xc step 0.5" in grid, grid


def test_no_traceback_after_the_osmesa_line(tmp_path):
    argv = ["render", *DESIGN, "--xc", "0.3", "-o", tmp_path / "c.gif", "--width", "64", "--height", "48",
            "--fps", "5", "--seconds", "0.4", "--no-ghost", "--gl", "osmesa"]
    done = subprocess.run([sys.executable, "-m", "compliant_grasp.analysis.cli", *map(str, argv)],
                          capture_output=True, text=True, timeout=300)
    if done.returncode == 0:
        pytest.skip("OSMesa is installed here: the render succeeded")
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert "osmesa" in done.stderr.lower() and not (tmp_path / "c.gif").exists()


API = {  # a quantity of models.bounds.BOUNDS -> (the Python API taking it, the CLI arguments giving it)
    "r": (lambda v: GraspObject(v, 0.0), lambda v: ["sweep", "--r", v]),
    "xc": (lambda v: GraspObject(0.5, v), lambda v: ["trial", *DESIGN, "--xc", v]),
    "k_ratio": (lambda v: FingerDesign(25, 45, v), lambda v: ["sweep", "--k-ratio", v]),
    "mu": (lambda v: Scenario(mu=v), lambda v: ["sweep", "--mu", v]),
    "xc_step": (lambda v: SweepGrid(xc_step=v), lambda v: ["sweep", "--xc-step", v]),
    "push_speed": (lambda v: Scenario(push_speed=v), lambda v: ["convergence", "--grid-step", "45", "--speeds", f"{v},{v}"]),
    "fast_speed": (lambda v: EngineScan("multi", fast_speed=v), lambda v: ["sweep", "--fast-speed", v]),
    "timestep": (lambda v: EngineOptions(timestep=v), lambda v: ["convergence", "--grid-step", "45", "--timesteps", v]),
}


@pytest.mark.parametrize("name", sorted(API))
def test_the_cli_and_the_api_share_one_table_of_bounds(name, capsys):
    """Just outside a bound both refuse the value; at the bound the CLI accepts what the API accepts."""
    from compliant_grasp.analysis.cli.parser import build_parser
    from compliant_grasp.models import ParameterError
    from compliant_grasp.models.bounds import BOUNDS

    make, argv = API[name]
    b = BOUNDS[name]
    outside = [b.high * 1.001, (b.low - 1e-3 * max(abs(b.low), 1e-3)), 1e-300 if b.low > 0 else -1e300]
    for v in outside:
        with pytest.raises(ParameterError):
            make(v)
        with pytest.raises(SystemExit) as exit_:
            build_parser().parse_args([str(a) for a in argv(repr(v))])
        assert exit_.value.code == 2
    for v in (b.low, b.high):
        build_parser().parse_args([str(a) for a in argv(repr(v))])
        if name != "timestep" or v <= 0.01:  # a coarse time step is refused for the model's time constants
            make(v)
    capsys.readouterr()
