"""The engine's multi-fidelity xc scan (problem.md section 7.8): a fast scan, certified where it decides.

A scan's values x_0 > x_1 > ... (outside in, :func:`.grid.xc_scan`) first run
at a fast push speed, from the outside in down to the first fast success ``f``
(or through the whole scan when none succeeds). The certified push speed (the
scenario's) then re-runs every value that can decide a reported result:

- the merged scan's first success ``m`` and the ``margin`` values just
  outside it: they give ``(xc)max`` and the outcome beyond it;
- where no fast value succeeds on a degenerate design (problem.md section
  2.5), the ``margin + 1`` innermost values (the outcome beyond is the
  innermost one's): no success is the expected answer there;
- both values of every change of fast outcome outside ``m``: where an outcome
  is about to change, a speed-dependent transient can move the change;
- every fast trial that ended in an engine error (an error is never an
  outcome, and the certified speed may run cleanly), and every fast trial
  whose outcome is one of ``recheck`` (by default ``jammed`` and
  ``released``): those ends are decided by the push's dynamics, not by its
  geometry. A jam is the base drive reaching its force bound, and the force
  includes the joints' viscous resistance, which grows with the speed; a
  release follows a slip or a snap, whose course depends on how fast the
  finger springs back against how fast the base moves. A deflection limit
  and a missed finger are reached through the same quasi-static geometry at
  either speed;
- where the certified trials leave no success at or outside ``f``, the scan
  goes on inward at the certified speed, ``chunk`` values at a time (fast
  values inside ``f`` are never used: which of them ran depends on scheduling).

Two kinds of scan are *walked* at the certified speed alone, from the outside
in, ``chunk`` values at a time, to the first certified success: the
single-speed scan of that cell. A straight finger (``phi2 = 0``) is never
scanned fast: its knee rests at the bifurcation between bending inwards and
outwards, and which way it goes is decided by the push's dynamics, so every
fast outcome on it is speed-dependent (:meth:`EngineScan.scans_fast`). And on
a design that is not degenerate a fast scan without any success cannot show
that the certified speed has none: a success can lie in a run of fast
deflection limits, reached at the fast speed before the finger closes.

Each value's merged outcome is the certified one where the certified trial is
part of the plan, else the fast one. The plan is replayed in rounds: a round's
requests depend only on the outcomes of earlier rounds, so the set of trials
that make up a scan is a function of trial outcomes alone, never of
scheduling, of what else a store holds, or of where a killed sweep resumed.
The sweep (which runs the requests) and the evaluation (which reads the merged
scan from a store) both call :func:`replay`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from .bounds import BOUNDS
from .errors import ParameterError
from .outcomes import Outcome
from .params import FingerDesign

MISSING = "missing"  # a lookup's answer for a trial that has not run (or is not stored)

SINGLE, MULTI = "single", "multi"
SCAN_KINDS = (SINGLE, MULTI)

Label = Outcome | None | str  # an outcome, None for an engine error, or MISSING


@dataclass(frozen=True)
class EngineScan:
    """How the engine scans xc.

    Attributes:
        kind: 'single' (every value at the scenario's push speed, to the first success: the reference and
            the default) or 'multi' (a fast scan, re-run at the scenario's speed where it decides; see the
            module docstring).
        fast_speed: the fast scan's push speed [l/s], 0.01..2 (``bounds.BOUNDS``); above the scenario's speed.
        margin: certified values just outside the first success, 1 <= margin <= 10.
        chunk: certified values queued at a time where the scan goes on inward, 1 <= chunk <= 32.
        recheck: outcomes (values of :class:`.outcomes.Outcome`) whose fast trials are always re-run.
    """

    kind: str = SINGLE
    fast_speed: float = 0.4
    margin: int = 2
    chunk: int = 4
    recheck: tuple[str, ...] = ("jammed", "released")

    def __post_init__(self):
        if self.kind not in SCAN_KINDS:
            raise ParameterError(f"EngineScan.kind={self.kind!r} is out of range; valid: {', '.join(SCAN_KINDS)}")
        BOUNDS["fast_speed"].check("EngineScan", "fast_speed", self.fast_speed)
        for name, low, high in (("margin", 1, 10), ("chunk", 1, 32)):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, int) or not low <= n <= high:
                raise ParameterError(f"EngineScan.{name}={n!r} is out of range; valid: integer {low} <= {name} <= {high}")
        names = {o.value for o in Outcome} - {Outcome.SUCCESS.value}
        if isinstance(self.recheck, str) or any(o not in names for o in self.recheck):
            raise ParameterError(f"EngineScan.recheck={self.recheck!r} is out of range; valid: a tuple of "
                                 f"{', '.join(sorted(names))}")
        object.__setattr__(self, "recheck", tuple(self.recheck))

    @property
    def multi(self) -> bool:
        return self.kind == MULTI

    def scans_fast(self, design: FingerDesign) -> bool:
        """Whether the design's scans start at the fast speed: in a multi-fidelity scan, every design but a
        straight finger (phi2 = 0), whose knee bends inwards or outwards as the push's dynamics decide."""
        return self.multi and design.phi2_deg != 0.0

    def label(self) -> str:
        if not self.multi:
            return "single-speed scan"
        return f"multi-fidelity scan (fast {self.fast_speed:g} l/s, margin {self.margin}, chunk {self.chunk})"


@dataclass(frozen=True)
class Replay:
    """Where a multi-fidelity scan stands.

    fast_missing: the first fast value the fast scan still needs (None once it reached its first success or
        its end); nothing certified is requested before.
    missing: certified values the current round needs and the lookup lacks (empty when the plan is done).
    merged: (index, 'fast' | 'certified') from the outside in, down to and including the first merged
        success, or to the first value not yet known.
    done: the plan asks for nothing more.
    walking: the scan is a walk at the certified speed (no fast value is part of it), so the values after
        ``missing`` are the ones it asks for next, unless one of ``missing`` succeeds.
    """

    fast_missing: int | None
    missing: tuple[int, ...]
    merged: tuple[tuple[int, str], ...]
    done: bool
    walking: bool = False


FAST, CERTIFIED = "fast", "certified"


def _merged(n: int, fast: list, certified: dict) -> tuple[list[tuple[int, str]], int | None, bool]:
    """The merged walk from the outside in: (index, source) pairs, the first success's index (or None), and
    whether the walk stopped at a value not yet known (beyond the fast scan, not certified)."""
    out = []
    for i in range(n):
        if i in certified:
            label, source = certified[i], CERTIFIED
        elif i < len(fast):
            label, source = fast[i], FAST
        else:
            return out, None, True
        out.append((i, source))
        if label is Outcome.SUCCESS:
            return out, i, False
    return out, None, False


def _requests(n: int, fast: list, certified: dict, plan: EngineScan) -> tuple[set[int], int | None]:
    """The certified values the plan asks for, given the fast scan and the certified outcomes so far (fast
    empty: a walk at the certified speed alone), and where they go on inward (None: they do not)."""
    walk, m, unknown = _merged(n, fast, certified)
    if unknown:  # the certified trials left no success at or outside the fast one: go on inward
        i = len(walk)
        return _inward_round(n, i, plan.chunk), i
    if not fast:
        return set(), None  # a walk ends at its first success or at the scan's end
    want: set[int] = set()
    end = m if m is not None else n - 1
    want.update(range(max(0, end - plan.margin), end + 1))
    last = min(end, len(fast) - 1)
    recheck = set(plan.recheck)
    for i in range(last + 1):
        if fast[i] is None or (fast[i] is not Outcome.SUCCESS and fast[i].value in recheck):
            want.add(i)
        if i < last and fast[i] != fast[i + 1]:
            want.update((i, i + 1))
    return want, None


def _inward_round(n: int, start: int, chunk: int) -> set[int]:
    """The certified values a round that goes on inward from start asks for."""
    return set(range(start, min(n, start + chunk)))


def _next_chunk(n: int, fast: list, certified: dict, start: int, chunk: int) -> int | None:
    """Where the next round goes on inward after a round that went on inward from start, found without
    walking the scan again: the values before start are unchanged, so when the round's values hold no success
    the walk reaches start + chunk and stops there, unknown. None when that does not follow (the round found
    a success, or start + chunk is the scan's end, a fast value or already certified)."""
    end = start + chunk
    if end >= n or end < len(fast) or end in certified:
        return None
    if any(certified[j] is Outcome.SUCCESS for j in range(start, end)):
        return None
    return end


def replay(n: int, fast: Callable[[int], Label], certified: Callable[[int], Label], plan: EngineScan,
           design: FingerDesign) -> Replay:
    """Replay the plan of a scan of n values of the design on looked-up outcomes.

    fast, certified: index -> the stored trial's outcome at that speed under the scan's stop reading (None
        for an engine error), or MISSING. fast is never looked up where the design is not scanned fast.
    """
    fast_labels: list = []
    if plan.scans_fast(design):
        for i in range(n):
            label = fast(i)
            if label == MISSING:
                return Replay(i, (), tuple((j, FAST) for j in range(len(fast_labels))), False)
            fast_labels.append(label)
            if label is Outcome.SUCCESS:
                break
    if design.degenerate is None and Outcome.SUCCESS not in fast_labels:
        fast_labels = []  # no fast success: walk the scan at the certified speed
    known: dict[int, Label] = {}
    inward = None  # where the last round went on inward
    while True:
        if inward is not None and (start := _next_chunk(n, fast_labels, known, inward, plan.chunk)) is not None:
            requests, inward = _inward_round(n, start, plan.chunk), start
        else:
            requests, inward = _requests(n, fast_labels, known, plan)
        new = sorted(i for i in requests if i not in known)
        if not new:
            break
        missing = []
        for i in new:
            label = certified(i)
            if label == MISSING:
                missing.append(i)
            else:
                known[i] = label
        if missing:  # the scan as far as the rounds before this one decide it
            walk, _, _ = _merged(n, fast_labels, {i: v for i, v in known.items() if i not in new})
            return Replay(None, tuple(missing), tuple(walk), False, not fast_labels)
    walk, _, _ = _merged(n, fast_labels, known)
    return Replay(None, (), tuple(walk), True, not fast_labels)
