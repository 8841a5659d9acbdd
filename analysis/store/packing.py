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

from dataclasses import replace

import numpy as np

from compliant_grasp.models import ContactPoint, ContactSite, ContactState, FingerPath, FingerResult, SnapEvent, TrialResult
from compliant_grasp.models.codes import state_code, states_of

DEFAULT_PATH_POINTS = 12
_STATE_CODE = {s: state_code(s) for s in ContactState}  # the stored path's state column: models.codes
_PATH_FIELDS = ("y", "th1", "th2", "px", "py", "fn", "ft")
_SITE = {s.value: s for s in ContactSite}


def _decimate(codes: np.ndarray, max_points: int) -> np.ndarray:
    """Indices of the steps kept: ends, every state change and its predecessor, then evenly spaced."""
    n = len(codes)
    if n <= max_points:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    change = codes[1:] != codes[:-1]  # change[j]: the state changes at step j + 1
    keep[1:] |= change
    keep[:-1] |= change
    room = max_points - int(np.count_nonzero(keep))
    if room > 0:
        keep[np.linspace(0, n - 1, room + 2).round().astype(int)] = True
    return np.flatnonzero(keep)


def _pack(y, th1, th2, codes, px, py, fn, ft, max_points: int) -> tuple[bytes, int]:
    """(the packed blob, the steps it keeps): see :func:`pack_columns`."""
    codes = np.asarray(codes)
    idx = _decimate(codes, max_points)
    y = np.asarray(y)[idx].astype("<f8")
    small = np.stack([np.asarray(c)[idx] for c in (th1, th2, px, py)]).astype("<f2")
    forces = np.stack([np.asarray(c)[idx] for c in (fn, ft)]).astype("<f4")
    return zlib.compress(struct.pack("<I", len(idx)) + y.tobytes() + small.tobytes() + forces.tobytes()
                         + codes[idx].astype(np.uint8).tobytes(), 6), len(idx)


def pack_columns(y, th1, th2, codes, px, py, fn, ft, max_points: int = DEFAULT_PATH_POINTS) -> bytes:
    """A path given as its columns (``codes``: the state codes of :mod:`models.codes`) as the store keeps it:
    zlib(n as uint32, y as n float64, th1 th2 px py as 4 x n float16, fn ft as 2 x n float32, n uint8 state
    codes), decimated to at most max_points steps.

    y stays float64 so that ``state_at`` compares travel exactly as on the full path. A backend's batch
    loop or worker packs its path here, from the arrays it recorded, without making a
    :class:`FingerPath` of every step.
    """
    return _pack(y, th1, th2, codes, px, py, fn, ft, max_points)[0]


def _codes(path: FingerPath) -> np.ndarray:
    return np.fromiter((_STATE_CODE[s] for s in path.state), dtype=np.uint8, count=len(path.state))


class PackedPath(FingerPath):
    """A path as a store of ``points`` path points keeps it: its packed ``blob``, which :func:`pack_path`
    returns as it is, and its ``n`` steps, read from the blob (as :func:`unpack_path` reads it) when first
    asked for.

    A trial packed where it is computed (a worker process, the engine's batch loop) reaches the main
    process as its blobs (a pickled PackedPath is its blob), ready to insert: the store writes the same
    bytes as from the full path, and the main process neither unpacks, decimates nor compresses.
    """

    def __init__(self, blob: bytes, points: int, n: int):
        for name, value in (("blob", blob), ("points", int(points)), ("n", int(n))):
            object.__setattr__(self, name, value)

    def __getattr__(self, name: str):
        """A path field, unpacked from the blob on first use (the instance then holds every field)."""
        if name not in _PATH_FIELDS and name != "state":
            raise AttributeError(name)
        path = unpack_path(self.blob)
        for field in (*_PATH_FIELDS, "state"):
            object.__setattr__(self, field, getattr(path, field))
        return getattr(self, name)

    def __len__(self) -> int:
        return self.n

    def __reduce__(self):
        return PackedPath, (self.blob, self.points, self.n)


def packed_columns(y, th1, th2, codes, px, py, fn, ft, max_points: int = DEFAULT_PATH_POINTS) -> PackedPath:
    """:func:`pack_columns`, as a PackedPath."""
    return _packed(_pack(y, th1, th2, codes, px, py, fn, ft, max_points), max_points)


def _packed(packed: tuple[bytes, int], points: int) -> PackedPath:
    blob, n = packed
    return PackedPath(blob, points, n)


def packed_path(path: FingerPath, max_points: int = DEFAULT_PATH_POINTS) -> PackedPath:
    """A path as a PackedPath for a store of max_points (a PackedPath for as many is returned as it is)."""
    if isinstance(path, PackedPath):
        pack_path(path, max_points)  # refuses another point count
        return path
    return _packed(_pack(path.y, path.th1, path.th2, _codes(path), path.px, path.py, path.fn, path.ft, max_points),
                   max_points)


def pack_path(path: FingerPath, max_points: int = DEFAULT_PATH_POINTS) -> bytes:
    """A path as the store keeps it (:func:`pack_columns`); a PackedPath's own blob, packed for max_points.

    A path packed for another number of points cannot be packed again as its full path would be: that is a
    ValueError, never a silently different row.
    """
    if isinstance(path, PackedPath):
        if path.points != max_points:
            raise ValueError(f"a path packed for {path.points} path points cannot be stored with {max_points}")
        return path.blob
    return pack_columns(path.y, path.th1, path.th2, _codes(path), path.px, path.py, path.fn, path.ft, max_points)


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
    """The trial with its paths packed for a store of path_points (:class:`PackedPath`); anything that is not
    a :class:`TrialResult` is returned as it is.

    A worker process that slims its trials sends the main process a few hundred bytes per finger instead
    of the whole path, and the store inserts each blob as it is (the bytes it packs from the full path).
    """

    def slim(f: FingerResult) -> FingerResult:
        if not len(f.path):
            return f
        return replace(f, path=packed_path(f.path, path_points))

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
