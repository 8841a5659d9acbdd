"""Snaps in the stored pushes (problem.md section 2, item 4), and the ``jammed`` pushes that remain.

:func:`snap_counts` counts one backend's snapped pushes, where they landed and
how those pushes ended; :func:`snap_decided` finds the analytic trials whose
outcome the jump rule decides (their outcome differs between
``jam_rule=snap`` and ``stop``); :func:`snap_matches` pairs the snaps of the two
backends in matched pushes, by the settled rule of problem.md section 7.6 (the
contact site and the configuration once settled) and by the travel rule
(identical labels, loss travels within SNAP_TRAVEL_TOL), and counts the
analytic snaps too small for the engine to see; :func:`jam_classes` groups the remaining
``jammed`` pushes by their message; :func:`collect_snaps` gathers all of it
for the report.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import (
    ClosureReading, ContactState, EngineOptions, Ending, Finger, FingersOption, JamRule, Link1Policy, SnapEvent,
)
from compliant_grasp.sim.detect import smallest_seen_jump

from .workspace import Cell, Scans

SNAP_TRAVEL_TOL = 0.005  # the travel rule: two snaps are one where their loss travels differ by at most this [l]
# the settled rule (problem.md section 7.6): two snaps are one where they land at one contact site with settled
# configurations within this in both joint angles [rad]: the backends' own disagreement on the same pushes where
# each loses equilibrium (SnapMatches.before_gap_deg; quick grid: median 1.96 deg, upper quartile 2.62 deg)
SNAP_CONFIG_TOL = math.radians(3.0)
DEGENERATE_NOTE = " (degenerate design"  # the suffix both backends append to a degenerate design's message


def _label(outcome) -> str:
    return "error" if outcome is None else outcome.value


@dataclass(frozen=True)
class SnapCounts:
    """One backend's snaps over its stored pushes (a push: one finger of one trial that touched the object).

    landed: contact state -> snap events that came to rest in it.
    ended: outcome (under the reading) -> snapped pushes that ended with it.
    """

    backend: str
    jam_rule: str
    pushes: int
    snapped: int
    events: int
    landed: dict[str, int]
    ended: dict[str, int]

    def to_json(self) -> dict:
        return {"backend": self.backend, "jam_rule": self.jam_rule, "pushes": self.pushes,
                "snapped_pushes": self.snapped, "snap_events": self.events, "landed": self.landed,
                "ended": self.ended}


def snap_counts(scans: Scans, reading: ClosureReading = ClosureReading(None)) -> SnapCounts:
    """Count the snapped pushes of every stored trial of the scans."""
    pushes = snapped = events = 0
    landed, ended = Counter(), Counter()
    for trials in scans.cells.values():
        for t in trials.values():
            for f in (t.right, t.left):
                if f.ending is Ending.NO_CONTACT:
                    continue
                pushes += 1
                if f.snaps:
                    snapped += 1
                    events += len(f.snaps)
                    landed.update(e.landed.value for e in f.snaps)
                    ended[_label(f.outcome(reading, t.scenario.mu))] += 1
    return SnapCounts(scans.backend, scans.jam_rule.value, pushes, snapped, events, dict(sorted(landed.items())),
                      dict(sorted(ended.items())))


@dataclass(frozen=True)
class SnapDecided:
    """The analytic trials whose outcome differs between jam_rule=snap and stop (the trials a snap decides).

    compared: trials stored under both rules; per_cell: design cell -> trials decided there;
    changes: (outcome under stop, outcome under snap) -> trials.
    """

    compared: int
    per_cell: dict[Cell, int]
    changes: dict[tuple[str, str], int]

    @property
    def decided(self) -> int:
        return sum(self.per_cell.values())

    def to_json(self) -> dict:
        return {"trials_under_both_rules": self.compared, "decided_by_a_snap": self.decided,
                "changes": [{"stop": a, "snap": b, "trials": n} for (a, b), n in sorted(self.changes.items())],
                "per_design": [{"phi1_deg": c[0], "phi2_deg": c[1], "k_ratio": c[2], "r": c[3], "trials": n}
                               for c, n in sorted(self.per_cell.items())]}


def snap_decided(snap: Scans, stop: Scans, reading: ClosureReading = ClosureReading(None),
                 fingers: FingersOption = FingersOption.INDEPENDENT) -> SnapDecided:
    """Compare one backend's trials under jam_rule=snap and stop, trial by trial, under one reading."""
    compared = 0
    per_cell, changes = Counter(), Counter()
    for cell, _, ts, tt in snap.matched(stop):
        compared += 1
        a, b = _label(stop.outcome(tt, reading, fingers)[0]), _label(snap.outcome(ts, reading, fingers)[0])
        if a != b:
            per_cell[cell] += 1
            changes[(a, b)] += 1
    return SnapDecided(compared, dict(per_cell), dict(changes))


@dataclass(frozen=True)
class SnapMatches:
    """Snaps of two backends in matched pushes (same trial, same finger); first: the analytic backend.

    both: pushes in which both backends snap; settled: those with a snap of each landing at one contact site with
    settled configurations within SNAP_CONFIG_TOL (problem.md section 7.6); matched: those with a snap of each
    within SNAP_TRAVEL_TOL of travel landing in the same contact state (the travel rule); near: those with such a
    pair whatever the landing; landed_pairs: (first's, second's) landed state of each push's first snap -> pushes;
    unseen_events: the first's snap events in matched pushes smaller than the engine's smallest seen jump;
    unseen_pushes: pushes only the first snaps in, every snap of them unseen; before_gap_deg, after_gap_deg: per
    push where both snap, the larger joint-angle difference [deg] between the first snaps' configurations where
    equilibrium is lost, and between the settled configurations of the closest pair at one site (NaN: none);
    examples: (cell, xc, finger) of pushes matched by the settled rule, else of pushes where both snap, designs
    that are not degenerate first, then in grid order (the overlay draws the first).
    """

    first: str
    second: str
    pushes: int
    only_first: int
    only_second: int
    both: int
    matched: int
    near: int = 0
    landed_pairs: dict[tuple[str, str], int] = field(default_factory=dict)
    examples: tuple[tuple[Cell, float, Finger], ...] = field(default=())
    settled: int = 0
    unseen_events: int = 0
    unseen_pushes: int = 0
    before_gap_deg: tuple[float, ...] = field(default=())
    after_gap_deg: tuple[float, ...] = field(default=())

    def gap_percentiles(self, which: str = "before") -> dict[str, float]:
        """Median, upper quartile and 90th percentile [deg] of before_gap_deg or after_gap_deg (NaN left out)."""
        v = np.array([g for g in (self.before_gap_deg if which == "before" else self.after_gap_deg) if g == g])
        at = {name: float(np.percentile(v, q)) if v.size else math.nan for name, q in (("median", 50), ("p75", 75),
                                                                                         ("p90", 90))}
        return {"n": int(v.size), **at}

    def to_json(self) -> dict:
        return {"first": self.first, "second": self.second, "matched_pushes": self.pushes,
                f"snapped_only_{self.first}": self.only_first, f"snapped_only_{self.second}": self.only_second,
                "snapped_both": self.both,
                "settled_rule": {"same_snap": self.settled, "share": self.settled / self.both if self.both else None,
                                 "config_tolerance_deg": math.degrees(SNAP_CONFIG_TOL),
                                 "loss_gap_deg": self.gap_percentiles("before"),
                                 "settled_gap_deg": self.gap_percentiles("after")},
                "travel_rule": {"same_snap": self.matched, "share": self.matched / self.both if self.both else None,
                                "within_travel_tolerance": self.near, "travel_tolerance": SNAP_TRAVEL_TOL},
                "unseen_by_the_engine": {"snap_events": self.unseen_events,
                                         f"pushes_snapping_only_{self.first}": self.unseen_pushes},
                "first_snap_landed": [{self.first: a, self.second: b, "pushes": n}
                                      for (a, b), n in sorted(self.landed_pairs.items(), key=lambda kv: -kv[1])]}


def _same_snap(fa, fb, landing: bool = True) -> bool:
    """Whether a snap of each lies within SNAP_TRAVEL_TOL of travel (and, with landing, lands in one state)."""
    return any(abs(ea.travel - eb.travel) <= SNAP_TRAVEL_TOL + 1e-12 and (ea.landed is eb.landed or not landing)
               for ea in fa.snaps for eb in fb.snaps)


def rest_site(state: ContactState) -> str:
    """Where a snap lands, its sliding or sticking left aside: tip, link2, link1, none (free) or two_point."""
    return "two_point" if state is ContactState.TWO_POINT else state.site.value


def settled_gap(ea: SnapEvent, eb: SnapEvent) -> float:
    """The larger joint-angle difference [rad] between two snaps' settled configurations (inf: other sites)."""
    if rest_site(ea.landed) != rest_site(eb.landed):
        return math.inf
    return max(abs(ea.th1_after - eb.th1_after), abs(ea.th2_after - eb.th2_after))


def _closest_settled(fa, fb) -> float:
    return min((settled_gap(ea, eb) for ea in fa.snaps for eb in fb.snaps), default=math.inf)


def seen_by_the_engine(e: SnapEvent, push_speed: float, engine: EngineOptions = EngineOptions()) -> bool:
    """Whether a jump is large enough to open an engine snap (problem.md section 7.6)."""
    jump = max(abs(e.th1_after - e.th1_before), abs(e.th2_after - e.th2_before))
    return jump >= smallest_seen_jump(push_speed, engine.joint_inertia)


def snap_matches(a: Scans, b: Scans, n_examples: int = 5) -> SnapMatches:
    """Pair the snaps of two backends push by push over their matched trials (a: the analytic backend)."""
    pushes = only_a = only_b = both = matched = near = settled = unseen = unseen_pushes = 0
    same, snapped_both, pairs, before, after = [], [], Counter(), [], []
    for cell, xc, ta, tb in a.matched(b, ordered=True):
        speed = tb.scenario.push_speed
        for fa, fb in ((ta.right, tb.right), (ta.left, tb.left)):
            if Ending.NO_CONTACT in (fa.ending, fb.ending):
                continue
            pushes += 1
            hidden = [not seen_by_the_engine(e, speed) for e in fa.snaps]
            unseen += sum(hidden)
            if fa.snaps and fb.snaps:
                both += 1
                snapped_both.append((cell, xc, fa.finger))
                near += _same_snap(fa, fb, landing=False)
                pairs[(fa.snaps[0].landed.value, fb.snaps[0].landed.value)] += 1
                ea, eb = fa.snaps[0], fb.snaps[0]
                before.append(math.degrees(max(abs(ea.th1_before - eb.th1_before), abs(ea.th2_before - eb.th2_before))))
                gap = _closest_settled(fa, fb)
                after.append(math.degrees(gap) if gap < math.inf else math.nan)
                if gap <= SNAP_CONFIG_TOL:
                    settled += 1
                    same.append((cell, xc, fa.finger))
                matched += _same_snap(fa, fb)
            elif fa.snaps:
                only_a += 1
                unseen_pushes += all(hidden)
            elif fb.snaps:
                only_b += 1
    picks = sorted(same or snapped_both, key=lambda e: (e[0][0] == 0.0 or e[0][1] == 0.0, e[0], -e[1]))
    examples = tuple(picks[:n_examples])
    return SnapMatches(a.backend, b.backend, pushes, only_a, only_b, both, matched, near, dict(pairs), examples,
                       settled, unseen, unseen_pushes, tuple(before), tuple(after))


@dataclass(frozen=True)
class JamClass:
    """The jammed pushes of one backend and jam rule that share a message (degenerate-design note removed)."""

    backend: str
    jam_rule: str
    policy: str
    message: str
    count: int
    degenerate: int

    def to_json(self) -> dict:
        return {"backend": self.backend, "jam_rule": self.jam_rule, "link1_policy": self.policy,
                "message": self.message, "pushes": self.count, "on_degenerate_designs": self.degenerate}


def jam_classes(scans: Scans) -> list[JamClass]:
    """The scans' jammed pushes (either finger) grouped by message, largest class first.

    A push-policy scan of actuate trials includes the reused push trials, so pass the policy's own scans.
    """
    counts, degenerate = Counter(), Counter()
    for cell, trials in scans.cells.items():
        for t in trials.values():
            if t.scenario.link1_policy is not scans.policy:
                continue  # a reused push trial is counted with the push scans
            for f in (t.right, t.left):
                if f.ending is Ending.JAMMED:
                    text = f.message.split(DEGENERATE_NOTE)[0]
                    counts[text] += 1
                    degenerate[text] += cell[0] == 0.0 or cell[1] == 0.0
    return [JamClass(scans.backend, scans.jam_rule.value, scans.policy.value, m, n, degenerate[m])
            for m, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))]


@dataclass(frozen=True)
class SnapReport:
    """Everything the report says about snaps and jams, from the scans of one store.

    counts: per backend and jam rule (push policy); decided: the analytic trials a snap decides (None without
    rows under both rules); matches: analytic (snap) against engine (None without both); overlay: the first
    matched example's deciding pushes with their paths, label -> FingerResult, with 'title'; jams: every
    scans' jammed classes.
    """

    counts: list[SnapCounts]
    decided: SnapDecided | None
    matches: SnapMatches | None
    overlay: dict | None
    jams: list[JamClass]

    def to_json(self) -> dict:
        return {"counts": [c.to_json() for c in self.counts],
                "decided_by_a_snap": self.decided.to_json() if self.decided else None,
                "matched_pushes": self.matches.to_json() if self.matches else None,
                "overlay": self.overlay["title"] if self.overlay else None,
                "jammed_classes": [j.to_json() for j in self.jams]}


def _overlay(store: ResultStore, scans: dict, example) -> dict:
    """The example push (cell, xc, finger) in analytic (both rules) and engine, with its stored paths."""
    cell, xc, finger = example
    out = {"title": f"({cell[0]:g}, {cell[1]:g}), k1/k2 {cell[2]:g}, r/l {cell[3]:g}, xc {xc:g}, "
                    f"{finger.value} finger"}
    for (backend, policy, rule), s in sorted(scans.items(), key=lambda kv: (kv[0][0], kv[0][2].value)):
        if policy is not Link1Policy.PUSH:
            continue
        t = s.trial(cell, xc)
        full = store.get(t.key) if t is not None else None
        if full is not None:
            out[f"{backend}, jam_rule={rule.value}"] = full.right if finger is Finger.RIGHT else full.left
    return out


def collect_snaps(store: ResultStore, scans: dict, reading: ClosureReading = ClosureReading(None),
                  fingers: FingersOption = FingersOption.INDEPENDENT) -> SnapReport:
    """The snap and jam statistics of the scans, keyed (backend, link-1 policy, jam rule)."""
    push = {(b, rule): s for (b, p, rule), s in scans.items() if p is Link1Policy.PUSH}
    counts = [snap_counts(s, reading) for _, s in sorted(push.items(), key=lambda kv: (kv[0][0], kv[0][1].value))]
    snap, stop, engine = (push.get(("analytic", JamRule.SNAP)), push.get(("analytic", JamRule.STOP)),
                          push.get(("engine", JamRule.SNAP)))
    decided = snap_decided(snap, stop, reading, fingers) if snap is not None and stop is not None else None
    matches = snap_matches(snap, engine) if snap is not None and engine is not None else None
    overlay = _overlay(store, scans, matches.examples[0]) if matches is not None and matches.examples else None
    jams = [j for _, s in sorted(scans.items(), key=lambda kv: (kv[0][0], kv[0][1].value, kv[0][2].value))
            for j in jam_classes(s)]
    return SnapReport(counts, decided, matches, overlay, jams)
