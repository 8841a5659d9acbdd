"""Which finished trials of a streamed scan are stored: exactly those the scan reads.

A streamed scan runs several xc values at once and stops at its first
success, so which values inward of that success had started before it was
found depends on timing (batch slots, the lookahead, what an interrupted run
had stored). Storing them would make the store, and every count read from
it, a function of scheduling: a resumed sweep would hold fewer trials than a
clean one. So a finished trial is held until its scan decides:

- a first-pass value j is stored once every value outward of it is known and
  none of them succeeded (the scan reads it), and dropped once one did;
- a multi-fidelity scan's certified value queued ahead of its plan's rounds
  is stored once the plan reads it, and dropped when the plan is done
  without it (a value a round asked for is stored when it finishes).

The stored set is then a function of trial outcomes alone. A kill loses the
held trials with the ones in flight; a rerun runs them again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from compliant_grasp.models import Outcome, TrialResult


@dataclass
class ReadSet:
    """One scan's held trials (see the module docstring). ``known``: first-pass outcomes by index, from the
    store or finished now (None: an engine error); ``edge``: the index of the first success, once known."""

    known: dict[int, Outcome | None] = field(default_factory=dict)
    first: dict[int, TrialResult] = field(default_factory=dict)
    certified: dict[int, TrialResult] = field(default_factory=dict)
    read: set[int] = field(default_factory=set)
    walked: int = 0
    edge: int | None = None

    def first_pass(self, j: int, outcome: Outcome | None, trial: TrialResult | None = None) -> list[TrialResult]:
        """First-pass value j is known (trial None: it was stored); the trials the scan now reads."""
        self.known[j] = outcome
        if trial is not None:
            if self.edge is not None and j > self.edge:
                return []
            self.first[j] = trial
        out = []
        while self.edge is None and self.walked in self.known:
            k = self.walked
            if k in self.first:
                out.append(self.first.pop(k))
            if self.known[k] is Outcome.SUCCESS:
                self.edge = k
                self.first.clear()  # inward of the first success: never read
            self.walked += 1
        return out

    def certified_done(self, j: int, trial: TrialResult, asked: bool) -> list[TrialResult]:
        """Certified value j finished; asked: a round of the plan asked for it (else it was queued ahead)."""
        if asked or j in self.read:
            return [trial]
        self.certified[j] = trial
        return []

    def plan_read(self, j: int) -> list[TrialResult]:
        """The plan read certified value j: a held trial of it is stored."""
        self.read.add(j)
        held = self.certified.pop(j, None)
        return [held] if held is not None else []

    def plan_done(self) -> None:
        """The plan asks for nothing more: the certified values it never read are dropped."""
        self.certified.clear()
