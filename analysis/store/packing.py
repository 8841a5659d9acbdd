"""A stored row's compact columns: the decimated path as a zlib blob, contacts and snap events as JSON text.

Paths keep at most ``max_points`` steps: every step where the contact state
changes, and the step before it, is always kept, so ``FingerPath.state_at``
answers exactly as on the full path.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Sequence

import numpy as np

from dataclasses import replace

from compliant_grasp.models import ContactPoint, ContactSite, ContactState, FingerPath, FingerResult, SnapEvent, TrialResult
from compliant_grasp.models.codes import state_code, states_of

DEFAULT_PATH_POINTS = 12
_STATE_CODE = {s: state_code(s) for s in ContactState}  # the stored path's state column: models.codes
_PATH_FIELDS = ("y", "th1", "th2", "px", "py", "fn", "ft")
_SITE = {s.value: s for s in ContactSite}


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
    return FingerPath(state=states_of(codes), **fields)


def slim_trial(trial, path_points: int = DEFAULT_PATH_POINTS):
    """The trial with its paths reduced to what a store of path_points keeps (pack, then unpack: the stored
    blob is unchanged); anything that is not a :class:`TrialResult` is returned as it is.

    Decimating a path already at most path_points long keeps every point, and float16 values survive a
    second cast, so a store writes the same bytes as from the full path. A worker process that slims its
    trials sends the main process a few hundred bytes per finger instead of the whole path.
    """

    def slim(f: FingerResult) -> FingerResult:
        return replace(f, path=unpack_path(pack_path(f.path, path_points))) if len(f.path) else f

    if not isinstance(trial, TrialResult):
        return trial
    return replace(trial, right=slim(trial.right), left=slim(trial.left))


def _contacts_text(contacts: Sequence[ContactPoint]) -> str:
    return json.dumps([[c.site.value, c.x, c.y, c.beta_rad] for c in contacts])


def parse_contacts(text: str) -> tuple[ContactPoint, ...]:
    """Contacts as stored: [[site, x, y, beta_rad], ...]."""
    if not text or text == "[]":
        return ()
    return tuple(ContactPoint(_SITE[s], x, y, b) for s, x, y, b in json.loads(text))


def _snaps_text(snaps: Sequence[SnapEvent]) -> str | None:
    """Snap events as stored: [[travel, th1, th2 before, th1, th2 after (radians), landed state(, settled
    travel)], ...], the settled travel only where the event has one; NULL if none."""
    if not snaps:
        return None
    return json.dumps([[e.travel, e.th1_before, e.th2_before, e.th1_after, e.th2_after, e.landed.value]
                       + ([] if e.settled_travel is None else [e.settled_travel]) for e in snaps])


def parse_snaps(text: str | None) -> tuple[SnapEvent, ...]:
    """The inverse of :func:`_snaps_text`."""
    if not text:
        return ()
    return tuple(SnapEvent(*row[:5], ContactState(row[5]), *row[6:]) for row in json.loads(text))
