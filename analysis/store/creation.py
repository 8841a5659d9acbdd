"""Creating a store's schema in one transaction, finishing one whose creation never completed, and adding
the columns a schema-4 store made before them lacks (with a note on stderr).

Creation runs as one SQLite transaction (the tables, the index, the view and
``PRAGMA user_version``), so a full disk or a kill leaves either a whole store
or no schema at all. A file that an earlier creation left half-made (schema
marker 0, a complete but empty ``trials`` table, no ``texts`` table or view) holds
nothing: it is made whole, not refused.
"""

from __future__ import annotations

import sqlite3
import sys

from .opening import StoreError


def create(db: sqlite3.Connection, path: str, schema_sql: str, version: int) -> None:
    """The whole schema and its version marker, in one transaction (WAL mode set first: it cannot change
    inside a transaction)."""
    try:
        db.execute("PRAGMA journal_mode=WAL")
        db.executescript(f"BEGIN IMMEDIATE;\n{schema_sql}\nPRAGMA user_version = {version};\nCOMMIT;")
    except sqlite3.Error as e:
        if db.in_transaction:
            db.execute("ROLLBACK")
        raise StoreError(f"{path}: the store cannot be created ({e}); the file holds no schema yet, "
                         f"a rerun creates it") from None


def unfinished(db: sqlite3.Connection, tables: set[str], columns: set[str], required: set[str],
               version: int) -> bool:
    """Whether the file is a store whose creation stopped part-way: see the module docstring."""
    if version != 0 or not required <= columns or not tables <= {"trials", "texts"}:
        return False
    views = {n for (n,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'view'")}
    if "texts" in tables and "trials_readable" in views:
        return False
    return db.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 0


def finish(db: sqlite3.Connection, path: str, schema_sql: str, version: int) -> None:
    """Make a half-made (empty) store whole: its schema statements are all ``IF NOT EXISTS``."""
    sys.stderr.write(f"compliant-grasp: note: {path}: an empty store whose creation never finished; "
                     f"its schema is completed\n")
    create(db, path, schema_sql, version)


def add_columns(db: sqlite3.Connection, path: str, missing: list[str], schema_sql: str, version: int) -> None:
    """Give a schema-4 store the TEXT columns it lacks (NULL in its rows), the view and the schema marker;
    says so on stderr, since the file changes."""
    if missing:
        sys.stderr.write(f"compliant-grasp: note: {path}: adds the column(s) {', '.join(missing)} this version "
                         f"writes (empty in the stored rows, which are kept)\n")
    try:
        with db:
            for c in missing:
                db.execute(f"ALTER TABLE trials ADD COLUMN {c} TEXT")
            if missing:
                db.execute("DROP VIEW IF EXISTS trials_readable")
        db.executescript(schema_sql + f"PRAGMA user_version = {version};")
    except sqlite3.Error as e:
        raise StoreError(f"{path}: the store cannot be updated ({e})") from None
