"""The persistent result store: one SQLite row per trial, committed as it finishes.

A row holds the trial's full parameters (design, object, scenario, backend
options), the backend and package version, the outcome under the default
reading (``two_point``, ``independent``) and both fingers' reading-free records
(:class:`~compliant_grasp.models.FingerResult`: ending, first contact, contacts
with their beta angles, travel, end deflections, the path compressed, and the
snap events as JSON text, full precision), so
that every closure reading and fingers option can be applied later without
solving again.

Messages and backend options are interned in a ``texts`` table (a sweep
repeats a few dozen texts hundreds of thousands of times); the view
``trials_readable`` shows them as text, and the CSV export reads it. A text's
id is assigned by SQLite inside the writing transaction (``BEGIN IMMEDIATE``:
one writer at a time across processes) and read back there, so several
processes writing into one store never give one id to two texts; an id, once
committed, never changes, and readers re-read the table on every query.

A file is a store when it has the ``trials`` table and ``PRAGMA user_version``
equal to :data:`SCHEMA`; a store is created only where no file exists (or an
empty one). Anything else (a folder, a text file, a damaged database, another
program's SQLite file, an older or newer schema) raises :class:`StoreError`
and is left unchanged. ``readonly=True`` opens with SQLite's ``mode=ro`` (a
store in a read-only folder or file is readable) and never creates a file.

The unique ``key`` is a hash over every parameter, the backend's options and
the row's version, the package version plus a hash of the source the backend
depends on (:func:`.versions.version_of`): a changed parameter, option or backend code
never reuses a row, and a rerun (``INSERT OR IGNORE``) never duplicates one.
WAL mode keeps committed rows safe when a writer is killed mid-sweep.

Paths are stored decimated to at most ``path_points`` steps (every step where
the contact state changes, and the step before it, is always kept, so
``FingerPath.state_at`` answers exactly as on the full path), travel as float64,
deflections and contact point as float16 and forces as float32 (for plots; the
end deflections are full-precision columns), zlib-compressed.
"""

from __future__ import annotations

import csv
import math
import sqlite3
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from compliant_grasp.models import (
    ClosureReading, ContactSite, Ending, Finger, FingerDesign, FingerPath, FingerResult, FingersOption,
    GraspObject, Scenario, Status, TrialResult, package_version,
)

from . import creation
from .keys import SCHEMA, _key, options_text, trial_key  # noqa: F401 (SCHEMA, trial_key: re-exported)
from .opening import StoreError, begin_write, connect
from .packing import (  # noqa: F401 (slim_trial: re-exported)
    DEFAULT_PATH_POINTS, _contacts_text, _snaps_text, pack_path, parse_contacts, parse_snaps, slim_trial, unpack_path,
)
from .versions import version_of

DEFAULT_PATH = "results/results.sqlite"


_FINGER_COLUMNS = ("ending", "first_contact", "yc0", "travel", "th1", "th2", "status", "message", "contacts", "path",
                   "snaps")
_FINGER_TYPES = {"path": "BLOB", "message": "INTEGER", "ending": "TEXT", "first_contact": "TEXT", "status": "TEXT",
                 "contacts": "TEXT", "snaps": "TEXT"}
_PARAM_COLUMNS = ("phi1_deg", "phi2_deg", "k_ratio", "k2", "link_length", "r", "xc",
                  "mu", "push_speed", "travel_limit", "link1_policy", "jam_rule")
_TEXT_PARAMS = ("link1_policy", "jam_rule")


_TEXT_COLUMNS = ("options", "message", "right_message", "left_message")  # stored as ids into texts
_ALL_COLUMNS = ("id", "key", "backend", *_PARAM_COLUMNS, "options", "version", "outcome", "finger", "status",
                "message", "first_contact", "theta1", "theta2",
                *(f"{side}_{c}" for side in ("right", "left") for c in _FINGER_COLUMNS), "created")


def _num(value: float) -> float | None:
    """NaN as NULL: SQLite has no NaN."""
    return None if value is None or not math.isfinite(value) else float(value)


def _nan(value) -> float:
    return math.nan if value is None else float(value)


def _finger_values(f: FingerResult, max_points: int, message_id) -> list:
    return [f.ending.value, f.first_contact.value, _num(f.first_contact_yc), _num(f.travel), _num(f.theta1),
            _num(f.theta2), f.status.value, message_id(f.message), _contacts_text(f.contacts),
            pack_path(f.path, max_points) if len(f.path) else None, _snaps_text(f.snaps)]


_SITE = {s.value: s for s in ContactSite}
_ENDING = {e.value: e for e in Ending}
_STATUS = {s.value: s for s in Status}
_EMPTY_PATH = FingerPath.empty()


def finger_from_values(finger: Finger, values: Sequence, with_path: bool = True) -> FingerResult:
    """A FingerResult from its stored columns (in ``_FINGER_COLUMNS`` order)."""
    ending, first, yc0, travel, th1, th2, status, message, contacts, path, snaps = values
    return FingerResult(
        finger=finger, ending=_ENDING[ending], first_contact=_SITE[first], first_contact_yc=_nan(yc0),
        travel=_nan(travel), theta1=_nan(th1), theta2=_nan(th2), contacts=parse_contacts(contacts),
        path=unpack_path(path) if with_path and path else _EMPTY_PATH, status=_STATUS[status], message=message or "",
        snaps=parse_snaps(snaps),
    )


def _schema_sql() -> str:
    params = ",\n".join(f"  {c} {'TEXT' if c in _TEXT_PARAMS else 'REAL'} NOT NULL" for c in _PARAM_COLUMNS)
    fingers = ",\n".join(
        f"  {side}_{c} {_FINGER_TYPES.get(c, 'REAL')}" for side in ("right", "left") for c in _FINGER_COLUMNS)
    readable = ", ".join(
        f"(SELECT text FROM texts WHERE id = t.{c}) AS {c}" if c.endswith("message") or c == "options" else f"t.{c}"
        for c in _ALL_COLUMNS)
    return f"""
CREATE TABLE IF NOT EXISTS trials (
  id INTEGER PRIMARY KEY,
  key TEXT NOT NULL UNIQUE,
  backend TEXT NOT NULL,
{params},
  options INTEGER NOT NULL,
  version TEXT NOT NULL,
  outcome TEXT,
  finger TEXT NOT NULL,
  status TEXT NOT NULL,
  message INTEGER NOT NULL,
  first_contact TEXT NOT NULL,
  theta1 REAL,
  theta2 REAL,
{fingers},
  created TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS trials_design ON trials (backend, link1_policy, r, k_ratio, phi1_deg, phi2_deg);
CREATE TABLE IF NOT EXISTS texts (id INTEGER PRIMARY KEY, text TEXT NOT NULL UNIQUE);
CREATE VIEW IF NOT EXISTS trials_readable AS SELECT {readable} FROM trials AS t;
"""


@dataclass(frozen=True)
class StoredTrial:
    """A stored row without its path: the parameters and both fingers, ready to reclassify."""

    key: str
    backend: str
    design: FingerDesign
    obj: GraspObject
    scenario: Scenario
    options: str
    version: str
    right: FingerResult
    left: FingerResult

    def trial(self) -> TrialResult:
        return TrialResult(self.backend, self.design, self.obj, self.scenario, self.right, self.left)


class ResultStore:
    """The SQLite store of trials (see the module docstring); use as a context manager.

    path: the database file; its folder is created. ':memory:' works for tests.
    path_points: the most path steps kept per finger.
    """

    def __init__(self, path: str | Path = DEFAULT_PATH, path_points: int = DEFAULT_PATH_POINTS,
                 readonly: bool = False):
        self.path = str(path)
        self.readonly = bool(readonly)
        self.path_points = int(path_points)
        self.version = package_version()  # of the package that wrote the rows
        self._keys: dict[tuple, str] = {}
        self._last_options: tuple[dict | None, str] | None = None
        self._text_ids: dict[str, int] = {}  # committed texts only: an id never changes once committed
        self._db = connect(self.path, self.readonly)
        try:
            self._check_schema()
        except BaseException:
            self._db.close()
            raise

    def _check_schema(self) -> None:
        """Refuse a file that is not a store of this schema; create the schema in a new, empty file."""
        try:
            tables = {n for (n,) in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            version = self._db.execute("PRAGMA user_version").fetchone()[0]
            columns = {row[1] for row in self._db.execute("PRAGMA table_info(trials)")}
        except sqlite3.DatabaseError as e:
            raise StoreError(f"{self.path}: not a readable SQLite database ({e}); left unchanged") from None
        if "trials" not in tables:
            if tables:
                raise StoreError(f"{self.path}: an SQLite file without a trials table, not a result store; "
                                 f"refused and left unchanged")
            if self.readonly:
                raise StoreError(f"{self.path}: an empty SQLite file, not a result store")
            self._write_schema()
            return
        required = set(_ALL_COLUMNS) - {"right_snaps", "left_snaps"}
        if not self.readonly and creation.unfinished(self._db, tables, columns, required, version):
            creation.finish(self._db, self.path, _schema_sql(), SCHEMA)
            return
        if version > SCHEMA or (version and version < SCHEMA):
            raise StoreError(f"{self.path}: store schema {version}, this version reads {SCHEMA}; "
                             f"use a new --store (the file is left unchanged)")
        if not required <= columns or "texts" not in tables:
            lacking = sorted(required - columns)
            what = f"no column {lacking[0]}" if lacking else "no texts table"
            raise StoreError(f"{self.path}: store schema older than {SCHEMA} ({what}), this version reads {SCHEMA}; "
                             f"use a new --store (the file is left unchanged)")
        if not self.readonly and (version != SCHEMA or not columns >= {"right_snaps", "left_snaps"}):
            self._add_snaps_columns(columns)

    def _write_schema(self) -> None:
        creation.create(self._db, self.path, _schema_sql(), SCHEMA)

    def _add_snaps_columns(self, have: set[str]) -> None:
        """Give a schema-4 store made before the snaps columns existed those columns (NULL: no snaps)."""
        missing = [f"{side}_snaps" for side in ("right", "left") if f"{side}_snaps" not in have]
        creation.add_columns(self._db, self.path, missing, _schema_sql(), SCHEMA)

    def _texts(self) -> dict[int, str]:
        """Every interned text by id, read now (another process may have added some)."""
        return {i: text for i, text in self._db.execute("SELECT id, text FROM texts")}

    def _intern(self, texts: Iterable[str]) -> dict[str, int]:
        """The ids of texts, inserting the new ones in the order given (the same sweep numbers its texts the
        same way in every run); call inside the write transaction."""
        ids = {}
        for t in dict.fromkeys(texts):
            if t in self._text_ids:
                ids[t] = self._text_ids[t]
                continue
            self._db.execute("INSERT OR IGNORE INTO texts (text) VALUES (?)", (t,))
            ids[t] = self._db.execute("SELECT id FROM texts WHERE text = ?", (t,)).fetchone()[0]
        return ids

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def version_of(self, backend: str) -> str:
        """The version stored with a backend's rows: the package version and its code's hash."""
        return version_of(backend)

    def key(self, backend: str, design, obj, scenario, options: dict | None = None) -> str:
        """The trial's key, computed once per trial and store (a sweep asks for it several times)."""
        memo = (backend, design, obj, scenario, self._options_text(options))
        k = self._keys.get(memo)
        if k is None:
            k = self._keys[memo] = _key(backend, design, obj, scenario, memo[-1], self.version_of(backend))
        return k

    def _options_text(self, options: dict | None) -> str:
        """:func:`options_text`, kept for the last options seen (a sweep keys every trial with the same ones)."""
        last = self._last_options
        if last is None or last[0] != options:
            last = self._last_options = (None if options is None else dict(options), options_text(options))
        return last[1]

    def count(self, backend: str | None = None) -> int:
        if backend is None:
            return self._db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
        return self._db.execute("SELECT COUNT(*) FROM trials WHERE backend = ?", (backend,)).fetchone()[0]

    def put(self, results: Iterable[TrialResult], options: dict | None = None) -> int:
        """Store finished trials in one transaction; returns how many were new (duplicates are ignored).

        The transaction takes the write lock first (``BEGIN IMMEDIATE``), then interns the texts and inserts
        the rows, so that the ids it reads back are the ones it commits.
        """
        if self.readonly:
            raise StoreError(f"{self.path}: opened read-only")
        now = datetime.now(timezone.utc).isoformat(timespec="seconds")
        rows = []
        opts = options_text(options)
        keep = str  # texts go in as themselves; _TEXT_COLUMNS are replaced by their ids below
        for t in results:
            outcome, finger = t.outcome_under(ClosureReading(None), FingersOption.INDEPENDENT)
            deciding = t.right if finger is Finger.RIGHT else t.left
            d, o, s = t.design, t.obj, t.scenario
            rows.append([
                self.key(t.backend, d, o, s, options), t.backend,
                d.phi1_deg, d.phi2_deg, d.k_ratio, d.k2, d.link_length, o.r, o.xc,
                s.mu, s.push_speed, s.travel_limit, s.link1_policy.value, s.jam_rule.value, opts, self.version_of(t.backend),
                outcome.value if outcome is not None else None, finger.value, t.status.value, t.message,
                deciding.first_contact.value, _num(deciding.theta1), _num(deciding.theta2),
                *_finger_values(t.right, self.path_points, keep),
                *_finger_values(t.left, self.path_points, keep), now,
            ])
        if not rows:
            return 0
        columns = _ALL_COLUMNS[1:]
        at = [columns.index(c) for c in _TEXT_COLUMNS]
        sql = f"INSERT OR IGNORE INTO trials ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})"
        db = self._db
        begin_write(db, self.path)
        try:
            ids = self._intern(row[i] or "" for row in rows for i in at)
            for row in rows:
                for i in at:
                    row[i] = ids[row[i] or ""]
            before = db.total_changes
            db.executemany(sql, rows)
            added = db.total_changes - before
            db.execute("COMMIT")
        except BaseException as e:
            if db.in_transaction:
                db.execute("ROLLBACK")
            if isinstance(e, sqlite3.Error):  # a full disk, an I/O error: the rows committed before stay
                raise StoreError(f"{self.path}: cannot be written ({e}); every trial committed before is kept") from None
            raise
        self._text_ids.update(ids)
        return added

    def _select(self, with_path: bool, where: str = "", args: Sequence = ()) -> list[StoredTrial]:
        finger_cols = [f"{side}_{c}" if (c != "path" or with_path) else "NULL"
                       for side in ("right", "left") for c in _FINGER_COLUMNS]
        sql = (f"SELECT key, backend, {', '.join(_PARAM_COLUMNS)}, options, version, {', '.join(finger_cols)} "
               f"FROM trials {where} ORDER BY id")
        out = []
        nf = len(_FINGER_COLUMNS)
        texts = self._texts()
        im = _FINGER_COLUMNS.index("message")
        designs: dict[tuple, FingerDesign] = {}
        scenarios: dict[tuple, Scenario] = {}
        for row in self._db.execute(sql, args):
            key, backend = row[0], row[1]
            p1, p2, k, k2, ll, r, xc, mu, speed, travel, policy, jam_rule = row[2:14]
            options, version = texts[row[14]], row[15]
            fv = list(row[16:])
            fv[im], fv[nf + im] = texts[fv[im]], texts[fv[nf + im]]
            design = designs.get(row[2:7]) or designs.setdefault(row[2:7], FingerDesign(p1, p2, k, k2, ll))
            scenario = scenarios.get(row[9:14]) or scenarios.setdefault(
                row[9:14], Scenario(mu=mu, push_speed=speed, travel_limit=travel, link1_policy=policy,
                                    jam_rule=jam_rule))
            out.append(StoredTrial(
                key, backend, design, GraspObject(r, xc), scenario, options, version,
                finger_from_values(Finger.RIGHT, fv[:nf], with_path),
                finger_from_values(Finger.LEFT, fv[nf:], with_path)))
        return out

    def get(self, key: str) -> StoredTrial | None:
        """One trial with its (decimated) paths, or None."""
        rows = self._select(True, "WHERE key = ?", (key,))
        return rows[0] if rows else None

    def find(self, backend: str, design, obj, scenario, options: dict | None = None) -> StoredTrial | None:
        return self.get(self.key(backend, design, obj, scenario, options))

    def trials(self, backend: str | None = None, with_path: bool = False) -> list[StoredTrial]:
        """Every stored trial (of one backend), in insertion order; paths only on request."""
        if backend is None:
            return self._select(with_path)
        return self._select(with_path, "WHERE backend = ?", (backend,))

    def export_csv(self, stream, backend: str | None = None) -> int:
        """Write every row (paths left out) as CSV with a header; returns the number of rows."""
        skip = {"right_path", "left_path"}
        cur = self._db.execute("SELECT * FROM trials_readable" + (" WHERE backend = ?" if backend else "") + " ORDER BY id",
                               (backend,) if backend else ())
        names = [d[0] for d in cur.description]
        keep = [i for i, n in enumerate(names) if n not in skip]
        writer = csv.writer(stream)
        writer.writerow([names[i] for i in keep])
        n = 0
        for row in cur:
            writer.writerow(["" if row[i] is None else row[i] for i in keep])
            n += 1
        return n

    def size_bytes(self) -> int:
        """The database size on disk (main file and WAL) [bytes]."""
        if self.path == ":memory:":
            return 0
        return sum(p.stat().st_size for p in (Path(self.path), Path(self.path + "-wal")) if p.exists())
