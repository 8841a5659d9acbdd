"""The atlas table of a result store: one row per experiment trial of the disagreement atlas, keyed like the trials.

An atlas experiment reruns a stored trial with one engine option changed, or at a
perturbed design, on either backend. Its row lives in the same SQLite file as the
trials, in the table ``atlas_trials``, apart from ``trials`` so that no sweep, scan
or report of the main grid ever reads it. Its ``key`` is the trials' own
:func:`.result_store.trial_key` (every parameter, the backend's options, the
backend's code version), so a changed option or backend code never reuses a row
and a rerun finds every row it needs and simulates nothing. A row holds the
trial's parameters, the options as canonical JSON, the outcome under the default
reading (``error`` for an engine error), the deciding finger, its ending, travel
and end deflections, the trial's message, and its share of the engine cost of the
batch it ran in (substeps and wall seconds, split evenly over the batch's trials).
Each :meth:`AtlasTable.put` is one transaction.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime, timezone

from compliant_grasp.models import ClosureReading, FingersOption, TrialResult

from .opening import StoreError, begin_write
from .result_store import ResultStore, options_text

ATLAS_SCHEMA = 1
_PARAMS = ("phi1_deg", "phi2_deg", "k_ratio", "k2", "link_length", "r", "xc", "mu", "push_speed", "travel_limit",
           "link1_policy", "jam_rule")
_COLUMNS = ("key", "backend", *_PARAMS, "options", "version", "outcome", "finger", "ending", "travel", "theta1",
            "theta2", "message", "steps", "wall_s", "created")
_TEXT = {"key", "backend", "link1_policy", "jam_rule", "options", "version", "outcome", "finger", "ending", "message",
         "created"}


def _schema_sql() -> str:
    cols = ",\n".join(f"  {c} {'TEXT' if c in _TEXT else 'REAL'}{' NOT NULL UNIQUE' if c == 'key' else ''}"
                      for c in _COLUMNS)
    return (f"CREATE TABLE IF NOT EXISTS atlas_trials (\n  id INTEGER PRIMARY KEY,\n{cols}\n);\n"
            "CREATE TABLE IF NOT EXISTS atlas_schema (version INTEGER NOT NULL);\n")


@dataclass(frozen=True)
class AtlasRow:
    """One stored experiment trial: its key and backend, outcome label ('error' for an engine error), the deciding
    finger's ending, travel [l] and end deflections [rad], the message, and its engine cost (substeps, wall s)."""

    key: str
    backend: str
    outcome: str
    finger: str
    ending: str
    travel: float | None
    theta1: float | None
    theta2: float | None
    message: str
    steps: float
    wall_s: float


class AtlasTable:
    """The ``atlas_trials`` table of an open :class:`ResultStore` (created on first write to a writable store)."""

    def __init__(self, store: ResultStore):
        self.store = store
        self._db = store._db
        try:
            if not self._exists():
                return
            (version,) = self._db.execute("SELECT MAX(version) FROM atlas_schema").fetchone()
        except sqlite3.Error as e:
            raise StoreError(f"{store.path}: the atlas table cannot be opened ({e})") from None
        if version != ATLAS_SCHEMA:
            raise StoreError(f"{store.path}: atlas table schema {version}, this version reads {ATLAS_SCHEMA}; "
                             f"use a new --store (the file is left unchanged)")

    def _exists(self) -> bool:
        return bool(self._db.execute("SELECT 1 FROM sqlite_master WHERE name = 'atlas_trials'").fetchone())

    def _create(self) -> None:
        self._db.executescript(_schema_sql())
        self._db.execute("INSERT INTO atlas_schema (version) VALUES (?)", (ATLAS_SCHEMA,))
        self._db.commit()

    def key(self, backend: str, design, obj, scenario, options: dict | None) -> str:
        """The row's key: the trials table's key of the same trial (:meth:`ResultStore.key`)."""
        return self.store.key(backend, design, obj, scenario, options)

    def put(self, results: Iterable[tuple[TrialResult, float, float]], options: dict | None) -> int:
        """Store finished trials (each with its substeps and wall seconds) run under options; returns how many
        were new."""
        if self.store.readonly:
            raise StoreError(f"{self.store.path}: opened read-only")
        now = datetime.now(timezone.utc).isoformat(timespec="seconds")
        opts = options_text(options)
        values = []
        for t, steps, wall in results:
            outcome, finger = t.outcome_under(ClosureReading(None), FingersOption.INDEPENDENT)
            f = t.right if finger.value == "right" else t.left
            d, o, s = t.design, t.obj, t.scenario
            values.append((self.key(t.backend, d, o, s, options), t.backend, d.phi1_deg, d.phi2_deg, d.k_ratio, d.k2,
                           d.link_length, o.r, o.xc, s.mu, s.push_speed, s.travel_limit, s.link1_policy.value,
                           s.jam_rule.value, opts, self.store.version_of(t.backend),
                           "error" if outcome is None else outcome.value, finger.value, f.ending.value,
                           _num(f.travel), _num(f.theta1), _num(f.theta2), t.message, float(steps), float(wall), now))
        if not values:
            return 0
        db = self._db
        if not self._exists():
            self._create()
        sql = f"INSERT OR IGNORE INTO atlas_trials ({', '.join(_COLUMNS)}) VALUES ({', '.join('?' * len(_COLUMNS))})"
        begin_write(db, self.store.path)
        try:
            before = db.total_changes
            db.executemany(sql, values)
            added = db.total_changes - before
            db.execute("COMMIT")
        except BaseException as e:
            if db.in_transaction:
                db.execute("ROLLBACK")
            if isinstance(e, sqlite3.Error):
                raise StoreError(f"{self.store.path}: cannot be written ({e}); every trial committed before is kept") \
                    from None
            raise
        return added

    def get_many(self, keys: Iterable[str]) -> dict[str, AtlasRow]:
        """The stored rows of these keys (absent keys are left out)."""
        if not self._exists():
            return {}
        wanted = list(dict.fromkeys(keys))
        out: dict[str, AtlasRow] = {}
        cols = "key, backend, outcome, finger, ending, travel, theta1, theta2, message, steps, wall_s"
        for i in range(0, len(wanted), 500):
            part = wanted[i:i + 500]
            sql = f"SELECT {cols} FROM atlas_trials WHERE key IN ({', '.join('?' * len(part))})"
            for row in self._db.execute(sql, part):
                out[row[0]] = AtlasRow(*row[:8], row[8] or "", row[9] or 0.0, row[10] or 0.0)
        return out

    def count(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM atlas_trials").fetchone()[0] if self._exists() else 0


def _num(v) -> float | None:
    return None if v is None or v != v else float(v)
