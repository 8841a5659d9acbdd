"""The stratified verdict: where the engine reproduces the analytic mechanics, and where not.

Matched trials (same design, object and scenario on both backends) fall into
one of three strata, tested in this order:

- ``degenerate``: phi1 = 0 or phi2 = 0 (problem.md section 2, item 5: tiny
  perturbations change their outcome);
- ``snap``: the deciding finger (under the reading) of either backend snapped
  during its push (problem.md section 2, item 4): the outcome then rests on
  where a jump lands, which a quasi-static solver and a dynamic engine reach
  by different means;
- ``quasi_static``: neither deciding finger snapped, on a design that is not
  degenerate: both backends follow one equilibrium branch, the case the
  engine should reproduce.

Outcome agreement is counted per stratum over matched trials. A design's
(xc)max is placed in a stratum by the trials that set it: on each backend the
trial at its (xc)max and the one at the grid value just outside; the design
is ``snap`` if the deciding finger snapped in any of these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from compliant_grasp.models import ClosureReading, FingersOption

from .workspace import Scans, Workspace

STRATA = ("quasi_static", "snap", "degenerate")
# how the headline names each stratum ("MuJoCo reproduces the mechanics where ...")
WHERE = {"quasi_static": "where both backends stay quasi-static", "snap": "where a snap decides the push",
         "degenerate": "on the degenerate designs (phi1 = 0 or phi2 = 0)"}
DESCRIPTIONS = {
    "quasi_static": "both backends stay quasi-static (no snap in the deciding finger's push of either) on a "
                    "design that is not degenerate",
    "snap": "a snap in the deciding finger's push of either backend (design not degenerate)",
    "degenerate": "degenerate designs (phi1 = 0 or phi2 = 0)",
}


@dataclass(frozen=True)
class Stratum:
    """Agreement of two backends within one stratum.

    matched, agreeing: matched trials and those whose outcomes are equal.
    designs, within_001, within_002: designs compared by (xc)max (both scans complete) and those that agree
        within 0.01 and 0.02 [l] (no success counted as 0).
    """

    name: str
    matched: int
    agreeing: int
    designs: int
    within_001: int
    within_002: int

    @property
    def description(self) -> str:
        return DESCRIPTIONS[self.name]

    @property
    def outcome_agreement(self) -> float:
        return self.agreeing / self.matched if self.matched else math.nan

    @property
    def share_001(self) -> float:
        return self.within_001 / self.designs if self.designs else math.nan

    @property
    def share_002(self) -> float:
        return self.within_002 / self.designs if self.designs else math.nan

    def to_json(self) -> dict:
        nan = (lambda v: None if math.isnan(v) else v)
        return {"stratum": self.name, "description": self.description, "matched_trials": self.matched,
                "agreeing": self.agreeing, "outcome_agreement": nan(self.outcome_agreement),
                "designs_compared": self.designs, "within_0.01": self.within_001, "within_0.02": self.within_002,
                "share_within_0.01": nan(self.share_001), "share_within_0.02": nan(self.share_002)}


@dataclass(frozen=True)
class Strata:
    """The three strata of one comparison (first backend against second, one reading)."""

    first: str
    second: str
    reading: str
    fingers: str
    jam_rule: str
    strata: tuple[Stratum, ...]

    def get(self, name: str) -> Stratum:
        return next(s for s in self.strata if s.name == name)

    def to_json(self) -> dict:
        return {"first": self.first, "second": self.second, "closure": self.reading, "fingers": self.fingers,
                "jam_rule": self.jam_rule, "strata": [s.to_json() for s in self.strata]}


def _deciding_snapped(scans: Scans, t, reading: ClosureReading, fingers: FingersOption) -> bool:
    finger = scans.outcome(t, reading, fingers)[1]
    return bool((t.right if finger.value == "right" else t.left).snaps)


def trial_stratum(cell, snapped: bool) -> str:
    """The stratum of a matched trial of design cell (phi1, phi2, k, r) whose deciding fingers did (not) snap."""
    if cell[0] == 0.0 or cell[1] == 0.0:
        return "degenerate"
    return "snap" if snapped else "quasi_static"


def edge_snapped(scans: Scans, ws: Workspace, cell, reading, fingers) -> bool:
    """Whether the deciding finger snapped in a trial that sets this backend's (xc)max of the cell."""
    w = ws.cells.get(cell)
    if w is None:
        return False
    for xc in (w.xc_max, w.xc_beyond):
        t = scans.trial(cell, xc) if xc is not None else None
        if t is not None and _deciding_snapped(scans, t, reading, fingers):
            return True
    return False


def strata(a: Scans, b: Scans, wa: Workspace, wb: Workspace, reading: ClosureReading = ClosureReading(None),
           fingers: FingersOption = FingersOption.INDEPENDENT) -> Strata:
    """Outcome and (xc)max agreement of two backends per stratum.

    a, b: the two backends' scans (same link-1 policy); wa, wb: their workspaces under reading and fingers.
    """
    matched = {s: 0 for s in STRATA}
    agreeing = {s: 0 for s in STRATA}
    for cell, _, ta, tb in a.matched(b):
        oa, _ = a.outcome(ta, reading, fingers)
        ob, _ = b.outcome(tb, reading, fingers)
        snapped = _deciding_snapped(a, ta, reading, fingers) or _deciding_snapped(b, tb, reading, fingers)
        s = trial_stratum(cell, snapped)
        matched[s] += 1
        agreeing[s] += oa == ob
    designs = {s: 0 for s in STRATA}
    w1 = {s: 0 for s in STRATA}
    w2 = {s: 0 for s in STRATA}
    for cell, ca in wa.cells.items():
        cb = wb.cells.get(cell)
        if cb is None or not (ca.complete and cb.complete):
            continue
        snapped = (edge_snapped(a, wa, cell, reading, fingers) or edge_snapped(b, wb, cell, reading, fingers))
        s = trial_stratum(cell, snapped)
        diff = abs(ca.value - cb.value)
        designs[s] += 1
        # 1e-6 absorbs the float rounding of grid values
        w1[s] += diff <= 0.01 + 1e-6
        w2[s] += diff <= 0.02 + 1e-6
    return Strata(a.backend, b.backend, reading.name, fingers.value, a.jam_rule.value,
                  tuple(Stratum(s, matched[s], agreeing[s], designs[s], w1[s], w2[s]) for s in STRATA))


def _pct(v: float) -> str:
    return "n/a" if math.isnan(v) else f"{100 * v:.1f} %"


# The pass rule of a stratum: outcomes agree on at least GOOD_OUTCOMES of its matched trials and (xc)max within
# 0.02 l on at least GOOD_XC of its designs.
GOOD_OUTCOMES, GOOD_XC = 0.95, 0.9


def reproduced(s: Stratum, good_outcomes: float = GOOD_OUTCOMES, good_xc: float = GOOD_XC) -> bool:
    """Whether a stratum passes the rule (a stratum without designs is judged on outcomes alone)."""
    return (s.matched == 0 or s.outcome_agreement >= good_outcomes) and (s.designs == 0 or s.share_002 >= good_xc)


def strata_headline(st: Strata, good_outcomes: float = GOOD_OUTCOMES, good_xc: float = GOOD_XC) -> tuple[str, str]:
    """(headline, explanation): where the engine reproduces the analytic mechanics and where not, per stratum.

    The explanation gives each stratum's figures; the thresholds are those of the report's overall verdict.

    A stratum counts as reproduced where outcomes agree on at least good_outcomes of its matched trials and
    (xc)max within 0.02 for at least good_xc of its designs (a stratum without designs is judged on outcomes).
    """
    yes, no = [], []
    for s in st.strata:
        if not s.matched and not s.designs:
            continue
        (yes if reproduced(s, good_outcomes, good_xc) else no).append(WHERE[s.name])
    if yes and no:
        head = f"MuJoCo reproduces the analytic mechanics {' and '.join(yes)}; it does not {' and '.join(no)}."
    elif yes:
        head = f"MuJoCo reproduces the analytic mechanics in every stratum: {', '.join(yes)}."
    elif no:
        head = f"MuJoCo does not reproduce the analytic mechanics in any stratum: {', '.join(no)}."
    else:
        head = "No stratified verdict: no matched trials."
    text = " ".join(
        f"{s.name.replace('_', '-')}: outcomes agree on {_pct(s.outcome_agreement)} of "
        f"{s.matched} matched trials, (xc)max within 0.02 for {_pct(s.share_002)} of {s.designs} designs "
        f"(within 0.01: {_pct(s.share_001)})." for s in st.strata)
    return head, (f"Strata (closure={st.reading}, fingers={st.fingers}, analytic jam_rule={st.jam_rule}): {text}")
