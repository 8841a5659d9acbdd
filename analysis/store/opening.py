"""Opening a result store's file: every path that cannot be one is refused with one line, before SQLite
touches it.

A store is written only through a path that is an SQLite file or does not
exist yet (its folder is created); a read opens an existing file with
``mode=ro`` and never creates one. Whether the file holds a store of this
schema is checked by :class:`.result_store.ResultStore` on the connection.

Before any work, an existing store passes SQLite's ``PRAGMA quick_check`` (a
damaged file is refused, not found broken after a sweep's trials were solved),
and a store opened for writing takes and releases the write lock once: a
store another process holds locked is waited for at most :data:`LOCK_WAIT_S`
seconds and then refused, with one line; every later write waits as long.
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from compliant_grasp.models import CompliantGraspError

SQLITE_MAGIC = b"SQLite format 3\x00"
# The most seconds a write waits for another writer's lock [s]: a sweep's commits take milliseconds, so
# a lock held this long is another program's (an open sqlite3 shell, a hung process).
LOCK_WAIT_S = 30.0


class StoreError(CompliantGraspError):
    """A path that is not a usable result store (the message names the path and why); the CLI exits 2."""


def connect(path: str, readonly: bool = False) -> sqlite3.Connection:
    """Connect after checking the path (see the module docstring); StoreError names what is wrong."""
    where = path
    if where == ":memory:":
        if readonly:
            raise StoreError("--store ':memory:' cannot be read: a store in memory is empty")
        return sqlite3.connect(where, timeout=LOCK_WAIT_S)
    if not where.strip():
        raise StoreError("--store '' is not a path; valid: a file path such as results/results.sqlite")
    file = Path(where)
    try:
        exists = file.exists()
        if file.is_dir():
            raise StoreError(f"{where}: is a directory, not a result store file")
        if exists and not file.is_file():
            raise StoreError(f"{where}: is not a regular file, not a result store")
        if exists and file.stat().st_size:
            with open(file, "rb") as f:
                if f.read(16) != SQLITE_MAGIC:
                    raise StoreError(f"{where}: is not an SQLite database, not a result store; left unchanged")
    except OSError as e:
        raise StoreError(f"{where}: cannot be read ({e.strerror or e})") from None
    if readonly:
        if not exists:
            raise StoreError(f"{where}: no result store there (a read command never creates one)")
        return _connect_readonly(file, where)
    folder = file.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise StoreError(f"{where}: its folder cannot be created ({e.strerror or e})") from None
    if not os.access(folder, os.W_OK | os.X_OK) or (exists and not os.access(file, os.R_OK | os.W_OK)):
        raise StoreError(f"{where}: not writable (a sweep needs to write the file and its folder)")
    try:
        db = sqlite3.connect(where, timeout=LOCK_WAIT_S)
        db.execute("PRAGMA synchronous=NORMAL")  # this connection only; WAL keeps committed rows safe
    except sqlite3.Error as e:
        raise StoreError(f"{where}: cannot be opened ({e})") from None
    try:
        if exists and file.stat().st_size:
            check_sound(db, where)
        begin_write(db, where)
        db.execute("ROLLBACK")
    except BaseException:
        db.close()
        raise
    return db


def check_sound(db: sqlite3.Connection, where: str) -> None:
    """StoreError unless ``PRAGMA quick_check`` finds the file sound (every page and index readable)."""
    try:
        problems = [p for (p,) in db.execute("PRAGMA quick_check")]
    except sqlite3.DatabaseError as e:
        problems = [str(e)]
    if problems != ["ok"]:
        raise StoreError(f"{where}: the database is damaged (quick_check: {problems[0]}); left unchanged: "
                         f"restore it from a copy, or sweep into a new --store")


def begin_write(db: sqlite3.Connection, where: str) -> None:
    """``BEGIN IMMEDIATE`` (the write lock), waiting at most LOCK_WAIT_S; StoreError in one line if it stays
    locked."""
    try:
        db.execute(f"PRAGMA busy_timeout = {int(LOCK_WAIT_S * 1000)}")
        db.execute("BEGIN IMMEDIATE")
    except sqlite3.OperationalError as e:
        if "locked" not in str(e) and "busy" not in str(e):
            raise StoreError(f"{where}: cannot be written ({e})") from None
        raise StoreError(f"{where}: locked by another writer for more than {LOCK_WAIT_S:g} s; every trial "
                         f"committed before is kept; rerun when the other writer is done") from None


def _connect_readonly(file: Path, where: str) -> sqlite3.Connection:
    """``mode=ro``; where SQLite cannot create the WAL index beside a store nobody can write (a read-only
    folder), ``immutable=1`` reads the file as it is."""
    uri = file.resolve().as_uri()
    last = None
    for flags in ("mode=ro", "mode=ro&immutable=1"):
        try:
            db = sqlite3.connect(f"{uri}?{flags}", uri=True, timeout=LOCK_WAIT_S)
            db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
        except sqlite3.Error as e:
            last = e
            continue
        try:
            check_sound(db, where)
        except StoreError:
            db.close()
            raise
        return db
    raise StoreError(f"{where}: cannot be read as a result store ({last})")
