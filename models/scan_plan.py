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
scan from a store) both call :func:`replay`. Beside the trials a round needs,
the replay names those worth running speculatively (a walk's next rounds), so
that the sweep only has to queue what is wanted and not queued, and withdraw
what is queued and no longer wanted; and it names the trials its rounds read
(never those only the speculation looked at): what the sweep stores.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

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


FAST, CERTIFIED = "fast", "certified"  # a trial's push speed: the plan's fast one, or the scenario's
Trial = tuple[int, str]  # (index of the xc value, FAST | CERTIFIED)


@dataclass(frozen=True)
class Replay:
    """Where a scan stands, and the trials it wants run.

    needed: (index, speed) trials the current round lacks: the plan cannot go on without them.
    speculative: trials worth running beside them (a walk's next rounds, as it would ask for them if none of
        its missing trials succeeds), from the outside in, so that needed and speculative together hold at
        most the replay's lookahead (or just needed, when it alone holds more).
    merged: (index, FAST | CERTIFIED) from the outside in, down to and including the first merged success,
        or as far as the rounds before the current one decide it.
    done: the plan asks for nothing more.
    walking: the current round is a walk's (see :func:`_walk`): a scan that walks keeps trials in flight
        ahead of its rounds.
    read: the trials whose outcomes the plan's rounds read, known ones and missing ones, from the current
        round outwards; never the lookups that only decide the speculative trials. A trial read once is
        read by every later replay of the scan (each round depends on earlier rounds' outcomes alone), so
        when the plan is done, ``read`` is the scan's trials: a function of trial outcomes alone.
    """

    needed: tuple[Trial, ...]
    speculative: tuple[Trial, ...]
    merged: tuple[tuple[int, str], ...]
    done: bool
    walking: bool = False
    read: tuple[Trial, ...] = ()

    @property
    def wanted(self) -> tuple[Trial, ...]:
        return self.needed + self.speculative


@dataclass(frozen=True)
class _Walk:
    """A walk's state: decided (index -> label) is what its finished rounds decide, from the outside in, down
    to its first success or its end; needed and ahead are indices (the current round's missing values, and
    those its next rounds would ask for)."""

    decided: dict
    needed: tuple[int, ...]
    ahead: tuple[int, ...]


def _walk(n: int, label: Callable[[int], Label], start: int, step: int, lookahead: int,
          peek: Callable[[int], Label] | None = None) -> _Walk:
    """A walk over values start, start + 1, ... at one speed, in rounds of step values, to its first success.

    This one concept is a first pass (the single-speed scan, a multi-fidelity scan's fast pass: step 1) and a
    certified walk (step ``chunk``). A round asks for all its values; the walk goes on to the next round only
    when the round is complete and holds no success. Where a round lacks values, the rounds after it are the
    ones the walk would ask for if none of the missing values succeeded: their missing values are the
    speculative ones, up to lookahead in all, and none beyond a round with a known success. The rounds'
    values are looked up with label, the speculative rounds' with peek (default: label).
    """
    decided: dict[int, Label] = {}
    s = start
    while s < n:
        labels = {i: label(i) for i in range(s, min(n, s + step))}
        needed = tuple(i for i, v in labels.items() if v == MISSING)
        if needed:
            return _Walk(decided, needed, _ahead(n, peek or label, s, step, lookahead - len(needed), labels))
        decided.update(labels)
        if Outcome.SUCCESS in labels.values():
            break
        s += step
    return _Walk(decided, (), ())


def _ahead(n: int, label: Callable[[int], Label], s: int, step: int, room: int, labels: dict) -> tuple[int, ...]:
    """The missing values of the rounds after the round at s, up to room of them (see :func:`_walk`)."""
    ahead: list[int] = []
    while room > len(ahead) and Outcome.SUCCESS not in labels.values():
        s += step
        if s >= n:
            break
        labels = {i: label(i) for i in range(s, min(n, s + step))}
        ahead += [i for i, v in labels.items() if v == MISSING][:room - len(ahead)]
    return tuple(ahead)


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


def _certification(n: int, fast: list, m: int | None, plan: EngineScan) -> set[int]:
    """The certified values a round asks for where the merged scan's first success is m (None: it has none):
    m with the margin outside it, every fast error and rechecked outcome, both values of every fast change."""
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
    return want


def _tagged(indices, speed: str) -> tuple[Trial, ...]:
    return tuple((i, speed) for i in indices)


def replay(n: int, fast: Callable[[int], Label], certified: Callable[[int], Label], plan: EngineScan,
           design: FingerDesign, lookahead: int = 0) -> Replay:
    """Replay the plan of a scan of n values of the design on looked-up outcomes: where it stands, what it wants.

    fast, certified: index -> the stored trial's outcome at that speed under the scan's stop reading (None
        for an engine error), or MISSING. fast is never looked up where the design is not scanned fast.
    lookahead: how many trials the scan may want at once, speculative ones included (0: only those needed);
        the speculative ones are looked up too.

    A single-speed scan is one walk at the certified speed, one value a round. A multi-fidelity scan walks its
    fast pass the same way, then certifies in rounds; where the certified trials leave no success at or
    outside the fast one (or no fast value is part of the scan), it walks on inward at the certified speed,
    ``chunk`` values a round.
    """
    read: dict[Trial, None] = {}

    def reading(lookup: Callable[[int], Label], speed: str) -> Callable[[int], Label]:
        def look(i: int) -> Label:
            read[i, speed] = None
            return lookup(i)
        return look

    state = _replay(n, reading(fast, FAST), reading(certified, CERTIFIED), fast, certified, plan, design, lookahead)
    return replace(state, read=tuple(read))


def _replay(n: int, fast: Callable[[int], Label], certified: Callable[[int], Label], peek_fast, peek_certified,
            plan: EngineScan, design: FingerDesign, lookahead: int) -> Replay:
    """:func:`replay` on lookups that record what the rounds read; peek_*: those of the speculative rounds."""
    if not plan.multi:
        w = _walk(n, certified, 0, 1, lookahead, peek_certified)
        merged = _tagged(w.decided, CERTIFIED)
        return Replay(_tagged(w.needed, CERTIFIED), _tagged(w.ahead, CERTIFIED), merged, not w.needed, bool(w.needed))
    fast_labels: list = []
    if plan.scans_fast(design):
        w = _walk(n, fast, 0, 1, lookahead, peek_fast)
        if w.needed:
            return Replay(_tagged(w.needed, FAST), _tagged(w.ahead, FAST), _tagged(w.decided, FAST), False, True)
        fast_labels = list(w.decided.values())
    if design.degenerate is None and Outcome.SUCCESS not in fast_labels:
        fast_labels = []  # no fast success: walk the scan at the certified speed
    known: dict[int, Label] = {}
    while True:
        walked, m, unknown = _merged(n, fast_labels, known)
        if unknown:  # the certified trials left no success at or outside the fast one: walk on inward
            w = _walk(n, certified, len(walked), plan.chunk, lookahead, peek_certified)
            known.update(w.decided)
            if w.needed:
                merged, _, _ = _merged(n, fast_labels, known)
                return Replay(_tagged(w.needed, CERTIFIED), _tagged(w.ahead, CERTIFIED), tuple(merged), False, True)
            continue  # the walk ended at its first success or at the scan's end
        if not fast_labels:
            break  # a walk ends at its first success or at the scan's end
        new = sorted(i for i in _certification(n, fast_labels, m, plan) if i not in known)
        if not new:
            break
        labels = {i: certified(i) for i in new}
        missing = tuple(i for i, v in labels.items() if v == MISSING)
        if missing:  # the scan as far as the rounds before this one decide it
            return Replay(_tagged(missing, CERTIFIED), (), tuple(walked), False, False)
        known.update(labels)
    walked, _, _ = _merged(n, fast_labels, known)
    return Replay((), (), tuple(walked), True, False)
