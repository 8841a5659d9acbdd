"""Outputs onto a full disk or past a file-size limit, and stores in a read-only folder.

Every output command (``report -o``, ``export -o``, ``render -o``, ``model -o``) that cannot write its file
exits 2 with one line naming the file, leaves no partial or temporary file, and keeps an earlier file of
that name as it was. A full disk is a 64 KiB tmpfs filled to the last block (root and ``mount`` needed);
the same cases also run past ``RLIMIT_FSIZE`` in a child process (writes fail with EFBIG), which needs
neither. A store in a read-only folder (a read-only bind mount as root, a 555 folder otherwise) can be
read by ``export`` and ``report``; ``sweep`` into it exits 2.
"""

from __future__ import annotations

import contextlib
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import FingerDesign, GraspObject, Scenario

from fake_backend import fake_trial

COMMANDS = ["export", "report", "model", "render", "render_mp4"]
EARLIER = b"an earlier file of this name\n"
DESIGN = ["--phi1", "25", "--phi2", "45", "--k-ratio", "0.1", "--r", "0.9", "--xc", "0.3"]


def _store(path: Path) -> Path:
    with ResultStore(path) as store:
        store.put([fake_trial(FingerDesign(25, 45, 0.1), GraspObject(0.5, x / 10), Scenario()) for x in range(5)])
    return path


def _commands(store: Path, out: Path) -> dict:
    """Each output command, the file it writes under out, and its argv."""
    return {
        "export": (out / "t.csv", ["export", "--store", store, "-o", out / "t.csv"]),
        "report": (out / "rep" / "index.html", ["report", "--store", store, "-o", out / "rep", "--phi-step", "45"]),
        "model": (out / "m.xml", ["model", *DESIGN, "-o", out / "m.xml"]),
        "render": (out / "c.gif", ["render", *DESIGN, "-o", out / "c.gif", "--width", "64", "--height", "48",
                                   "--fps", "5", "--seconds", "0.4", "--no-ghost"]),
        "render_mp4": (out / "c.mp4", ["render", *DESIGN, "-o", out / "c.mp4", "--width", "64", "--height", "48",
                                       "--fps", "5", "--seconds", "0.4", "--no-ghost"]),
    }


def _reason(command: str, os_reason: str) -> str:
    """What the line says: the OS's reason, or for MP4 (ffmpeg, a child process, writes it) the check's."""
    return "incomplete MP4" if command == "render_mp4" else os_reason


def _prepare(target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(EARLIER)


def _check_one_line(rc, err: str, target: Path) -> str:
    err = err.strip()
    assert rc == 2, err
    assert err and "\n" not in err and "Traceback" not in err, err
    assert str(target.parent) in err, err
    assert target.read_bytes() == EARLIER
    assert not [p for p in target.parent.rglob(".*partial*")], "a temporary file was left"
    return err


@contextlib.contextmanager
def _tmpfs(folder: Path, size: str = "64k"):
    folder.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("a full disk needs a tmpfs mount: not root here (the RLIMIT_FSIZE cases run instead)")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"mount -t tmpfs is not allowed here ({done.stderr.decode().strip()}); "
                    "the RLIMIT_FSIZE cases run instead")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=True)


def _fill(folder: Path) -> None:
    """Write a filler file until the file system has no block left."""
    with open(folder / "filler", "wb", buffering=0) as f:
        with contextlib.suppress(OSError):
            while True:
                f.write(b"\0" * 512)
    with pytest.raises(OSError):
        (folder / "probe").write_bytes(b"x")


@pytest.mark.parametrize("command", COMMANDS)
def test_an_output_onto_a_full_disk_exits_2_and_keeps_the_earlier_file(command, tmp_path, capsys):
    store = _store(tmp_path / "good.sqlite")
    with _tmpfs(tmp_path / "disk") as disk:
        target, argv = _commands(store, disk)[command]
        _prepare(target)
        _fill(disk)
        rc = main([str(a) for a in argv])
        assert _reason(command, "No space left on device") in _check_one_line(rc, capsys.readouterr().err, target)


CHILD = "import sys\nfrom compliant_grasp.analysis.cli.main import main\nsys.exit(main(sys.argv[1:]))\n"


def _no_file_growth():
    resource.setrlimit(resource.RLIMIT_FSIZE, (0, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))


@pytest.mark.parametrize("command", COMMANDS)
def test_an_output_past_the_file_size_limit_exits_2_and_keeps_the_earlier_file(command, tmp_path):
    store = _store(tmp_path / "good.sqlite")
    target, argv = _commands(store, tmp_path / "out")[command]
    _prepare(target)
    done = subprocess.run([sys.executable, "-c", CHILD, *map(str, argv)], capture_output=True, text=True,
                          preexec_fn=_no_file_growth, timeout=120)
    assert _reason(command, "File too large") in _check_one_line(done.returncode, done.stderr, target)


@contextlib.contextmanager
def _read_only(folder: Path):
    """folder made read-only: remounted read-only as root (who ignores permissions), mode 555 otherwise."""
    if os.geteuid() != 0:
        folder.chmod(0o555)
        try:
            yield folder
        finally:
            folder.chmod(0o755)
        return
    view = folder.with_name(folder.name + "_ro")
    view.mkdir()
    if subprocess.run(["mount", "--bind", str(folder), str(view)], capture_output=True).returncode != 0:
        pytest.skip("root here, so a 555 folder is writable, and mount --bind is not allowed")
    try:
        subprocess.run(["mount", "-o", "remount,ro,bind", str(view)], check=True, capture_output=True)
        yield view
    finally:
        subprocess.run(["umount", "-l", str(view)], check=True)


def test_a_store_in_a_read_only_folder_is_read_but_not_swept_into(tmp_path, capsys):
    folder = tmp_path / "results"
    folder.mkdir()
    _store(folder / "good.sqlite")
    for side in ("-wal", "-shm"):
        Path(str(folder / "good.sqlite") + side).unlink(missing_ok=True)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    with _read_only(folder) as ro:
        with pytest.raises(OSError):
            (ro / "probe").write_text("x")
        assert main(["export", "--store", str(ro / "good.sqlite"), "-o", str(tmp_path / "t.csv")]) == 0
        assert len((tmp_path / "t.csv").read_text().splitlines()) == 6
        assert main(["report", "--store", str(ro / "good.sqlite"), "-o", str(tmp_path / "rep"),
                     "--phi-step", "45"]) == 0
        assert (tmp_path / "rep" / "index.html").stat().st_size > 0
        capsys.readouterr()
        sweep = ["sweep", "--backend", "analytic", "--phi-step", "45", "--k-ratio", "1", "--r", "0.5",
                 "--xc-step", "0.5"]
        for store in (ro / "good.sqlite", ro / "new.sqlite"):
            rc = main([*sweep, "--store", str(store)])
            err = capsys.readouterr().err.strip()
            assert rc == 2 and err and "\n" not in err and "Traceback" not in err, err
            assert str(store) in err or "read-only" in err, err
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_a_sweep_onto_a_full_disk_exits_2_and_its_rerun_goes_on(tmp_path, capsys):
    """A store on a 64 KiB disk: the sweep that fills it exits 2 with one line, and so does the rerun (the
    store was created whole, so the rerun opens it rather than refusing a half-made file)."""
    sweep = ["sweep", "--backend", "analytic", "--phi-step", "45", "--xc-step", "0.5", "--r", "0.5",
             "--k-ratio", "1"]
    with _tmpfs(tmp_path / "disk") as disk:
        for _ in range(2):
            rc = main([*sweep, "--store", str(disk / "s.sqlite")])
            err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln or "Traceback" in ln]
            assert rc == 2 and len(err) == 1, err
            assert "s.sqlite" in err[0] and ("full" in err[0] or "No space" in err[0]), err
