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
``trials_readable`` shows them as text, and the CSV export reads it.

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
import hashlib
import json
import math
import sqlite3
import struct
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from compliant_grasp.models import (
    ClosureReading, ContactPoint, ContactSite, ContactState, Ending, Finger, FingerDesign, FingerPath,
    FingerResult, FingersOption, GraspObject, Scenario, SnapEvent, Status, TrialResult, package_version,
)

from compliant_grasp.models.codes import state_code, state_of

from .versions import version_of

DEFAULT_PATH = "results/results.sqlite"
DEFAULT_PATH_POINTS = 12
SCHEMA = 4

_STATE_CODE = {s: state_code(s) for s in ContactState}  # the stored path's state column: models.codes
_PATH_FIELDS = ("y", "th1", "th2", "px", "py", "fn", "ft")

_FINGER_COLUMNS = ("ending", "first_contact", "yc0", "travel", "th1", "th2", "status", "message", "contacts", "path",
                   "snaps")
_FINGER_TYPES = {"path": "BLOB", "message": "INTEGER", "ending": "TEXT", "first_contact": "TEXT", "status": "TEXT",
                 "contacts": "TEXT", "snaps": "TEXT"}
_PARAM_COLUMNS = ("phi1_deg", "phi2_deg", "k_ratio", "k2", "link_length", "r", "xc",
                  "mu", "push_speed", "travel_limit", "link1_policy", "jam_rule")
_TEXT_PARAMS = ("link1_policy", "jam_rule")


_ALL_COLUMNS = ("id", "key", "backend", *_PARAM_COLUMNS, "options", "version", "outcome", "finger", "status",
                "message", "first_contact", "theta1", "theta2",
                *(f"{side}_{c}" for side in ("right", "left") for c in _FINGER_COLUMNS), "created")


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def options_text(options: dict | None) -> str:
    """The backend options as stored: canonical JSON, or '' for a backend without options."""
    return "" if not options else _canonical(options)


def trial_key(backend: str, design: FingerDesign, obj: GraspObject, scenario: Scenario,
              options: dict | None = None, version: str | None = None) -> str:
    """The unique key of a trial: sha256 (first 128 bits, hex) over every parameter, the options and the version."""
    text = _canonical({
        "backend": backend, "design": design.as_dict(), "object": obj.as_dict(),
        "scenario": scenario.as_dict(), "options": options_text(options),
        "version": version or package_version(), "schema": SCHEMA,
    })
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _decimate(path: FingerPath, max_points: int) -> np.ndarray:
    """Indices of the steps kept: ends, every state change and its predecessor, then evenly spaced."""
    n = len(path)
    if n <= max_points:
        return np.arange(n)
    codes = np.array([_STATE_CODE[s] for s in path.state])
    change = np.flatnonzero(codes[1:] != codes[:-1]) + 1
    keep = set(change.tolist()) | set((change - 1).tolist()) | {0, n - 1}
    room = max_points - len(keep)
    if room > 0:
        keep |= set(np.linspace(0, n - 1, room + 2).round().astype(int).tolist())
    return np.array(sorted(keep))


def pack_path(path: FingerPath, max_points: int = DEFAULT_PATH_POINTS) -> bytes:
    """A path as zlib(n as uint32, y as n float64, th1 th2 px py as 4 x n float16, fn ft as 2 x n float32,
    n uint8 state codes).

    y stays float64 so that ``state_at`` compares travel exactly as on the full path.
    """
    idx = _decimate(path, max_points)
    y = np.asarray(path.y)[idx].astype("<f8")
    small = np.stack([np.asarray(getattr(path, f))[idx] for f in _PATH_FIELDS[1:5]]).astype("<f2")
    forces = np.stack([np.asarray(getattr(path, f))[idx] for f in _PATH_FIELDS[5:]]).astype("<f4")
    codes = np.array([_STATE_CODE[path.state[i]] for i in idx], dtype=np.uint8)
    return zlib.compress(struct.pack("<I", len(idx)) + y.tobytes() + small.tobytes() + forces.tobytes()
                         + codes.tobytes(), 6)


def unpack_path(blob: bytes | None) -> FingerPath:
    """The inverse of :func:`pack_path` (float16 precision except travel, decimated steps)."""
    if not blob:
        return FingerPath.empty()
    raw = zlib.decompress(blob)
    (n,) = struct.unpack_from("<I", raw)
    y = np.frombuffer(raw, dtype="<f8", count=n, offset=4).copy()
    small = np.frombuffer(raw, dtype="<f2", count=4 * n, offset=4 + 8 * n).reshape(4, n).astype(float)
    forces = np.frombuffer(raw, dtype="<f4", count=2 * n, offset=4 + 16 * n).reshape(2, n).astype(float)
    codes = np.frombuffer(raw, dtype=np.uint8, count=n, offset=4 + 24 * n)
    fields = dict(zip(_PATH_FIELDS, (y, *small, *forces)))
    return FingerPath(state=tuple(state_of(c) for c in codes), **fields)


def _contacts_text(contacts: Sequence[ContactPoint]) -> str:
    return json.dumps([[c.site.value, c.x, c.y, c.beta_rad] for c in contacts])


def parse_contacts(text: str) -> tuple[ContactPoint, ...]:
    """Contacts as stored: [[site, x, y, beta_rad], ...]."""
    if not text or text == "[]":
        return ()
    return tuple(ContactPoint(_SITE[s], x, y, b) for s, x, y, b in json.loads(text))


def _snaps_text(snaps: Sequence[SnapEvent]) -> str | None:
    """Snap events as stored: [[travel, th1, th2 before, th1, th2 after (radians), landed state], ...]; NULL if none."""
    if not snaps:
        return None
    return json.dumps([[e.travel, e.th1_before, e.th2_before, e.th1_after, e.th2_after, e.landed.value]
                       for e in snaps])


def parse_snaps(text: str | None) -> tuple[SnapEvent, ...]:
    """The inverse of :func:`_snaps_text`."""
    if not text:
        return ()
    return tuple(SnapEvent(y, b1, b2, a1, a2, ContactState(s)) for y, b1, b2, a1, a2, s in json.loads(text))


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

    def __init__(self, path: str | Path = DEFAULT_PATH, path_points: int = DEFAULT_PATH_POINTS):
        self.path = str(path)
        if self.path != ":memory:":
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        self.path_points = int(path_points)
        self._db = sqlite3.connect(self.path, timeout=30.0)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_schema_sql())
        self._add_snaps_columns()
        self.version = package_version()  # of the package that wrote the rows
        self._keys: dict[tuple, str] = {}
        self._messages = {text: i for i, text in self._db.execute("SELECT id, text FROM texts")}
        self._new_messages: dict[str, int] = {}

    def _add_snaps_columns(self) -> None:
        """Give a store made before the snaps columns existed those columns (NULL: no snaps) and the view."""
        have = {row[1] for row in self._db.execute("PRAGMA table_info(trials)")}
        missing = [f"{side}_snaps" for side in ("right", "left") if f"{side}_snaps" not in have]
        if missing:
            with self._db:
                for c in missing:
                    self._db.execute(f"ALTER TABLE trials ADD COLUMN {c} TEXT")
                self._db.execute("DROP VIEW IF EXISTS trials_readable")
            self._db.executescript(_schema_sql())

    def _message_id(self, text: str) -> int:
        """The id of a message or options text, interned on first use (written with the next commit)."""
        i = self._messages.get(text)
        if i is None:
            i = self._messages[text] = len(self._messages) + 1
            self._new_messages[text] = i
        return i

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
        memo = (backend, design, obj, scenario, options_text(options))
        k = self._keys.get(memo)
        if k is None:
            k = self._keys[memo] = trial_key(backend, design, obj, scenario, options, self.version_of(backend))
        return k

    def known_keys(self, backend: str | None = None) -> set[str]:
        """Keys of the stored trials (of one backend, or all)."""
        if backend is None:
            rows = self._db.execute("SELECT key FROM trials")
        else:
            rows = self._db.execute("SELECT key FROM trials WHERE backend = ?", (backend,))
        return {k for (k,) in rows}

    def count(self, backend: str | None = None) -> int:
        if backend is None:
            return self._db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
        return self._db.execute("SELECT COUNT(*) FROM trials WHERE backend = ?", (backend,)).fetchone()[0]

    def put(self, results: Iterable[TrialResult], options: dict | None = None) -> int:
        """Store finished trials in one transaction; returns how many were new (duplicates are ignored)."""
        now = datetime.now(timezone.utc).isoformat(timespec="seconds")
        rows = []
        message_id = self._message_id
        opts = options_text(options)
        for t in results:
            outcome, finger = t.outcome_under(ClosureReading(None), FingersOption.INDEPENDENT)
            deciding = t.right if finger is Finger.RIGHT else t.left
            d, o, s = t.design, t.obj, t.scenario
            rows.append([
                self.key(t.backend, d, o, s, options), t.backend,
                d.phi1_deg, d.phi2_deg, d.k_ratio, d.k2, d.link_length, o.r, o.xc,
                s.mu, s.push_speed, s.travel_limit, s.link1_policy.value, s.jam_rule.value, message_id(opts), self.version_of(t.backend),
                outcome.value if outcome is not None else None, finger.value, t.status.value, message_id(t.message),
                deciding.first_contact.value, _num(deciding.theta1), _num(deciding.theta2),
                *_finger_values(t.right, self.path_points, message_id),
                *_finger_values(t.left, self.path_points, message_id), now,
            ])
        if not rows:
            return 0
        columns = _ALL_COLUMNS[1:]
        sql = f"INSERT OR IGNORE INTO trials ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})"
        with self._db:
            self._db.executemany("INSERT OR IGNORE INTO texts (id, text) VALUES (?, ?)",
                                 [(i, m) for m, i in self._new_messages.items()])
            self._new_messages.clear()
            before = self._db.total_changes
            self._db.executemany(sql, rows)
            return self._db.total_changes - before

    def _select(self, with_path: bool, where: str = "", args: Sequence = ()) -> list[StoredTrial]:
        finger_cols = [f"{side}_{c}" if (c != "path" or with_path) else "NULL"
                       for side in ("right", "left") for c in _FINGER_COLUMNS]
        sql = (f"SELECT key, backend, {', '.join(_PARAM_COLUMNS)}, options, version, {', '.join(finger_cols)} "
               f"FROM trials {where} ORDER BY id")
        out = []
        nf = len(_FINGER_COLUMNS)
        texts = {i: m for m, i in self._messages.items()}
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
