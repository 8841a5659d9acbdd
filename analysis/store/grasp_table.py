"""The grasp table of a result store: one row per grasp test, keyed like the trials (problem.md section 8).

A grasp test closes both fingers at the end of one engine push and holds the
object (rigid hold with mu = 0 and the scenario's mu, compliant hold). Its row
lives in the same SQLite file as the trials, in the table ``grasps``, and holds
the trial's full parameters, the stopping rule the push ran under, the engine
options and the grasp options as canonical JSON, the version of the engine code
that decided it, how the push ended, whether a grasp test ran (only a push in
which the object touches a finger gets one), the rigid verdict (``form``,
``force`` or ``none``), the compliant strength [grip torque / l] and the whole
grasp record as JSON (per-direction displacements and strengths, the closed
contacts, the capture contacts).

The unique ``key`` is a hash over all of these inputs and the version, so a
changed option or engine code never reuses a row, and a rerun (``INSERT OR
IGNORE``) never duplicates one: a killed study resumes where it stopped and
ends with the rows a clean run writes. Each :meth:`GraspTable.put` is one
transaction, so a kill loses at most the tests in flight.
"""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3
from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import datetime, timezone

from compliant_grasp.models import (
    ContactSite, Finger, FingerDesign, GraspObject, GraspResult, Outcome, Scenario, Status, TrialResult,
)

from .grasp_packing import grasp_result, push_finger

from .opening import StoreError
from .result_store import ResultStore, options_text

GRASP_SCHEMA = 1
VERDICTS = ("form", "force", "none")  # the rigid hold's verdicts, strongest first

_PARAMS = ("phi1_deg", "phi2_deg", "k_ratio", "k2", "link_length", "r", "xc", "mu", "push_speed", "travel_limit",
           "link1_policy", "jam_rule")
_COLUMNS = ("key", "trial_key", *_PARAMS, "stop_rule", "engine_options", "grasp_options", "version", "push_outcome",
            "finger", "first_contact", "tested", "status", "message", "verdict", "strength", "wall_s", "record",
            "created")
_TEXT = {"key", "trial_key", "link1_policy", "jam_rule", "stop_rule", "engine_options", "grasp_options", "version",
         "push_outcome", "finger", "first_contact", "status", "message", "verdict", "record", "created"}
_NOT_NULL = {"key", "trial_key", *_PARAMS, "stop_rule", "engine_options", "grasp_options", "version", "finger",
             "first_contact", "tested", "status", "message", "record", "created"}


def _schema_sql() -> str:
    cols = ",\n".join(
        f"  {c} {'TEXT' if c in _TEXT else ('INTEGER' if c == 'tested' else 'REAL')}"
        f"{' NOT NULL' if c in _NOT_NULL else ''}{' UNIQUE' if c == 'key' else ''}" for c in _COLUMNS)
    return (f"CREATE TABLE IF NOT EXISTS grasps (\n  id INTEGER PRIMARY KEY,\n{cols}\n);\n"
            "CREATE INDEX IF NOT EXISTS grasps_cell ON grasps (stop_rule, r, k_ratio, phi1_deg, phi2_deg);\n"
            "CREATE TABLE IF NOT EXISTS grasp_schema (version INTEGER NOT NULL);\n")


def grasp_key(design: FingerDesign, obj: GraspObject, scenario: Scenario, stop_rule: str, engine_options: dict | None,
              grasp_options: dict | None, version: str) -> str:
    """The unique key of a grasp test: sha256 (first 128 bits, hex) over every input and the engine's version."""
    text = json.dumps({"design": design.as_dict(), "object": obj.as_dict(), "scenario": scenario.as_dict(),
                       "stop_rule": stop_rule, "engine": options_text(engine_options),
                       "grasp": options_text(grasp_options), "version": version, "schema": GRASP_SCHEMA},
                      sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


@dataclass(frozen=True)
class GraspRow:
    """One grasp test as stored.

    stop_rule: where the robot stopped before the close (problem.md section 8.1): ``push_end``, where the tested
        finger's push ended (two-point contact, the deflection limit or a jam); ``deflection_limit``, the push-on
        rule: a captured push goes on to the deflection limit, a jam or a release (a push that never captured has
        the push_end test; ``record['pushed_on']`` names the fingers pushed on, ``record['capture']`` their pushes
        as captured, ``record['reused']`` the fingers whose test is the push_end row's).
    push_outcome: how the push ended under the default reading (None: an engine error in the push).
    finger: the finger the push's outcome is credited to; first_contact: that finger's first contact site.
    tested: whether the fingers were closed and held (the object touched a finger during the push).
    verdict: ``form``, ``force`` or ``none`` (None when not tested or on an engine error).
    strength: the compliant hold's strength, the least release force over the directions [grip torque / l]
        (inf: held to the ramp's end in every direction; NaN when not tested or on an error). With both
        fingers tested (each finger's push stops the robot where it ends), the better of the two tests.
    wall_s: the grasp test's share of the engine's wall time [s].
    record: the grasp record as JSON-ready data (per-direction displacements and strengths, contacts).
    """

    design: FingerDesign
    obj: GraspObject
    scenario: Scenario
    stop_rule: str
    push_outcome: Outcome | None
    finger: Finger
    first_contact: ContactSite
    tested: bool
    status: Status
    message: str = ""
    verdict: str | None = None
    strength: float = math.nan
    wall_s: float = 0.0
    record: dict = field(default_factory=dict, compare=False)
    key: str = ""
    trial_key: str = ""
    version: str = ""
    grasp_options: str = ""  # as stored (canonical JSON); set when read back

    def __post_init__(self):
        if self.verdict is not None and self.verdict not in VERDICTS:
            raise ValueError(f"GraspRow.verdict={self.verdict!r}; valid: {', '.join(VERDICTS)} or None")

    @property
    def ok(self) -> bool:
        return self.status is Status.OK

    def judged(self, view: str) -> tuple[str | None, float]:
        """(verdict, strength) over the tests a stopping rule's view counts: ``two_point`` (the paper's rule, read
        from push_end rows) only the tests whose push was a capture; any other view (``push_end``, or
        ``deflection_limit`` on its own rows) every test of the row (its own verdict and strength); the best
        verdict and the larger strength."""
        if view != "two_point":
            return self.verdict, self.strength
        tests = [t for t in self.record.get("tests", ()) if t.get("hold") and t["status"] == "ok"
                 and t["push_ending"] == "two_point"]
        if not tests or not self.ok:
            return None, math.nan
        verdict = min((t["hold"]["verdict"] for t in tests), key=VERDICTS.index)
        strength = max(math.inf if t["hold"]["strength_min"] is None else t["hold"]["strength_min"] for t in tests)
        return verdict, strength

    def push(self) -> TrialResult:
        """The push this row starts from (both fingers, no paths), to classify under any closure reading."""
        p = self.record["push"]
        return TrialResult("engine", self.design, self.obj, self.scenario, push_finger(Finger.RIGHT, p["right"]),
                           push_finger(Finger.LEFT, p["left"]))

    def tests(self) -> list[GraspResult]:
        """The grasp tests of this trial's touching fingers, as the engine returned them."""
        return [grasp_result(t, self.design, self.obj, self.scenario) for t in self.record.get("tests", ())]

    @property
    def cell(self) -> tuple[float, float, float, float]:
        return (self.design.phi1_deg, self.design.phi2_deg, self.design.k_ratio, self.obj.r)


def _num(v: float) -> float | None:
    """NaN as NULL (SQLite has no NaN); an infinite strength (held to the ramp's end) is stored as itself."""
    return None if v is None or math.isnan(v) else float(v)


class GraspTable:
    """The ``grasps`` table of an open :class:`ResultStore` (created on first use of a writable store)."""

    def __init__(self, store: ResultStore):
        self.store = store
        self._db = store._db
        try:
            have = {n for (n,) in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if "grasps" not in have:
                if store.readonly:
                    return
                self._db.executescript(_schema_sql())
                self._db.execute("INSERT INTO grasp_schema (version) VALUES (?)", (GRASP_SCHEMA,))
                self._db.commit()
                return
            (version,) = self._db.execute("SELECT MAX(version) FROM grasp_schema").fetchone()
        except sqlite3.Error as e:
            raise StoreError(f"{store.path}: the grasp table cannot be opened ({e})") from None
        if version != GRASP_SCHEMA:
            raise StoreError(f"{store.path}: grasp table schema {version}, this version reads {GRASP_SCHEMA}; "
                             f"use a new --store (the file is left unchanged)")

    def _exists(self) -> bool:
        return bool(self._db.execute("SELECT 1 FROM sqlite_master WHERE name = 'grasps'").fetchone())

    def key(self, design, obj, scenario, stop_rule: str, engine_options: dict | None, grasp_options: dict | None,
            version: str) -> str:
        return grasp_key(design, obj, scenario, stop_rule, engine_options, grasp_options, version)

    def put(self, rows: Iterable[GraspRow], engine_options: dict | None, grasp_options: dict | None) -> int:
        """Store finished grasp tests (each with its key set) in one transaction; returns how many were new."""
        if self.store.readonly:
            raise StoreError(f"{self.store.path}: opened read-only")
        now = datetime.now(timezone.utc).isoformat(timespec="seconds")
        eng, grasp = options_text(engine_options), options_text(grasp_options)
        values = []
        for g in rows:
            d, o, s = g.design, g.obj, g.scenario
            values.append((g.key, g.trial_key, d.phi1_deg, d.phi2_deg, d.k_ratio, d.k2, d.link_length, o.r, o.xc,
                           s.mu, s.push_speed, s.travel_limit, s.link1_policy.value, s.jam_rule.value, g.stop_rule,
                           eng, grasp, g.version, g.push_outcome.value if g.push_outcome is not None else None,
                           g.finger.value, g.first_contact.value, int(g.tested), g.status.value, g.message or "",
                           g.verdict, _num(g.strength), _num(g.wall_s),
                           json.dumps(g.record, sort_keys=True, default=_json_default), now))
        if not values:
            return 0
        sql = f"INSERT OR IGNORE INTO grasps ({', '.join(_COLUMNS)}) VALUES ({', '.join('?' * len(_COLUMNS))})"
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            before = db.total_changes
            db.executemany(sql, values)
            added = db.total_changes - before
            db.execute("COMMIT")
        except BaseException:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise
        return added

    def rows(self, stop_rule: str | None = None, engine_options: dict | str | None = None,
             grasp_options: dict | str | None = None, version: str | None = None) -> list[GraspRow]:
        """The stored grasp tests (of one stopping rule, options and version when given), in insertion order."""
        if not self._exists():
            return []
        where, args = [], []
        for column, value in (("stop_rule", stop_rule), ("engine_options", engine_options),
                              ("grasp_options", grasp_options), ("version", version)):
            if value is not None:
                where.append(f"{column} = ?")
                args.append(value if isinstance(value, str) or column in ("stop_rule", "version")
                            else options_text(value))
        sql = (f"SELECT {', '.join(_COLUMNS)} FROM grasps" + (f" WHERE {' AND '.join(where)}" if where else "")
               + " ORDER BY id")
        return [_row(dict(zip(_COLUMNS, r))) for r in self._db.execute(sql, args)]

    def find(self, key: str) -> GraspRow | None:
        """The stored grasp row with this key, or None."""
        if not self._exists():
            return None
        hit = self._db.execute(f"SELECT {', '.join(_COLUMNS)} FROM grasps WHERE key = ?", (key,)).fetchone()
        return _row(dict(zip(_COLUMNS, hit))) if hit else None

    def known_keys(self) -> set[str]:
        if not self._exists():
            return set()
        return {k for (k,) in self._db.execute("SELECT key FROM grasps")}

    def count(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM grasps").fetchone()[0] if self._exists() else 0


def _json_default(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "value"):
        return value.value
    return str(value)


def _row(c: dict) -> GraspRow:
    design = FingerDesign(c["phi1_deg"], c["phi2_deg"], c["k_ratio"], c["k2"], c["link_length"])
    scenario = Scenario(mu=c["mu"], push_speed=c["push_speed"], travel_limit=c["travel_limit"],
                        link1_policy=c["link1_policy"], jam_rule=c["jam_rule"])
    return GraspRow(design, GraspObject(c["r"], c["xc"]), scenario, c["stop_rule"],
                    Outcome(c["push_outcome"]) if c["push_outcome"] else None, Finger(c["finger"]),
                    ContactSite(c["first_contact"]), bool(c["tested"]), Status(c["status"]), c["message"],
                    c["verdict"], math.nan if c["strength"] is None else c["strength"],
                    0.0 if c["wall_s"] is None else c["wall_s"], json.loads(c["record"]), c["key"], c["trial_key"],
                    c["version"], c["grasp_options"])
