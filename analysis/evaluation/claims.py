"""The paper's claims (problem.md section 6), each evaluated automatically on a workspace.

Every claim is turned into a stated numerical test (``ClaimResult.test``) on
one backend's workspace under one reading, and returns the numbers it used and
a verdict: True (holds), False (does not hold) or None (the grid lacks the
panels the claim needs). The tests' thresholds are our reading of the paper's
words; they are written out in the report next to each verdict.

The *optimum region* of a panel is the set of designs whose (xc)max lies within
``OPTIMUM_BAND`` of the panel's maximum; a design without success counts as
(xc)max = 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from compliant_grasp.models import ContactSite, Outcome

from .workspace import Workspace

OPTIMUM_BAND = 0.02  # [l]: two grid steps below the panel maximum
CONTOUR = 0.05  # [l]: the paper's contour interval
K_RATIOS = (0.1, 1.0, 10.0)
RADII = (0.1, 0.5, 0.9)


@dataclass(frozen=True)
class ClaimResult:
    """One claim's evaluation: verdict True / False / None (not evaluable), with its numbers."""

    id: str
    claim: str
    test: str
    verdict: bool | None
    numbers: dict = field(default_factory=dict)
    detail: str = ""

    @property
    def verdict_text(self) -> str:
        return {True: "holds", False: "does not hold", None: "not evaluable"}[self.verdict]

    def to_json(self) -> dict:
        return {"id": self.id, "claim": self.claim, "test": self.test, "verdict": self.verdict_text,
                "numbers": self.numbers, "detail": self.detail}


def _values(ws: Workspace, k: float, r: float) -> dict[tuple[float, float], float]:
    return {d: w.value for d, w in ws.panel(k, r).items() if w.complete}


def _has(ws: Workspace, ks=K_RATIOS, rs=RADII) -> bool:
    """Whether every needed panel exists and the scans of all its designs are complete, except
    possibly degenerate ones (phi1 = 0 or phi2 = 0, problem.md section 2 item 5), which are then left out."""
    panels = [ws.panel(k, r) for k in ks for r in rs]
    return all(p and all(w.complete for (p1, p2), w in p.items() if p1 > 0 and p2 > 0) for p in panels)


def optimum_region(ws: Workspace, k: float, r: float, band: float = OPTIMUM_BAND) -> list[tuple[float, float]]:
    """Designs (phi1, phi2) [deg] within band [l] of the panel's maximum (xc)max."""
    values = _values(ws, k, r)
    if not values:
        return []
    best = max(values.values())
    return sorted(d for d, v in values.items() if v >= best - band - 1e-9)


def _span(values) -> float:
    values = list(values)
    return max(values) - min(values) if values else 0.0


def _missing(cid, claim, test, ws: Workspace | None = None, designs=()) -> ClaimResult:
    """Not evaluable, saying why: the named designs off this grid's phi step, or incomplete panels."""
    off = [d for d in designs if ws is not None and any(a % ws.grid.phi_step_deg for a in d)]
    why = (f"{' and '.join(f'({a:g}, {b:g})' for a, b in off)} not on this grid (phi step "
           f"{ws.grid.phi_step_deg:g} deg)" if off else "the stored scans lack (complete) panels this claim needs")
    return ClaimResult(cid, claim, test, None, {}, why)


def claim_max_independent_of_k(ws: Workspace) -> ClaimResult:
    claim = "The maximum of (xc)max over (phi1, phi2) does not change with k1/k2."
    test = "for each r/l, the three k1/k2 panels' maxima differ by at most 0.01 (one grid step)"
    if not _has(ws):
        return _missing("max_independent_of_k", claim, test)
    maxima = {r: {k: ws.maximum(k, r)[0] for k in K_RATIOS} for r in RADII}
    spread = {r: _span(m.values()) for r, m in maxima.items()}
    ok = all(s <= 0.01 + 1e-9 for s in spread.values())
    return ClaimResult("max_independent_of_k", claim, test, ok,
                       {"maxima": {str(r): {str(k): v for k, v in m.items()} for r, m in maxima.items()},
                        "spread": {str(r): s for r, s in spread.items()}})


def claim_phi1_breadth(ws: Workspace) -> ClaimResult:
    claim = ("k1/k2 changes the size of the optimum region for the larger objects: "
             "the region is broader in phi1 when k1 < k2.")
    test = (f"for r/l = 0.5 and 0.9, the phi1 span of the optimum region (within {OPTIMUM_BAND} of the maximum) "
            "is larger at k1/k2 = 0.1 than at 10")
    if not _has(ws, rs=(0.5, 0.9)):
        return _missing("phi1_breadth", claim, test)
    spans = {r: {k: _span(p1 for p1, _ in optimum_region(ws, k, r)) for k in K_RATIOS} for r in (0.5, 0.9)}
    sizes = {r: {k: len(optimum_region(ws, k, r)) for k in K_RATIOS} for r in (0.5, 0.9)}
    ok = all(spans[r][0.1] > spans[r][10.0] for r in (0.5, 0.9))
    return ClaimResult("phi1_breadth", claim, test, ok,
                       {"phi1_span_deg": {str(r): {str(k): v for k, v in s.items()} for r, s in spans.items()},
                        "region_size": {str(r): {str(k): v for k, v in s.items()} for r, s in sizes.items()}})


def claim_region_shrinks_and_moves(ws: Workspace) -> ClaimResult:
    claim = "The optimum region shrinks and moves towards larger phi2 as r/l grows."
    test = ("for every k1/k2, the optimum region's size does not grow from r/l = 0.1 to 0.5 to 0.9 and is smaller "
            "at 0.9 than at 0.1, and its mean phi2 does not fall and is larger at 0.9 than at 0.1")
    if not _has(ws):
        return _missing("region_shrinks_moves", claim, test)
    sizes, phi2 = {}, {}
    for k in K_RATIOS:
        regions = [optimum_region(ws, k, r) for r in RADII]
        sizes[str(k)] = [len(g) for g in regions]
        phi2[str(k)] = [float(np.mean([p2 for _, p2 in g])) for g in regions]
    ok = all(s[0] >= s[1] >= s[2] and s[2] < s[0] and p[0] <= p[1] <= p[2] and p[2] > p[0]
             for s, p in zip(sizes.values(), phi2.values()))
    return ClaimResult("region_shrinks_moves", claim, test, ok,
                       {"region_size_by_r": sizes, "mean_phi2_deg_by_r": phi2, "radii": list(RADII)})


def claim_contour_below_max(ws: Workspace) -> ClaimResult:
    claim = "For r/l = 0.9 the contour just below the maximum is (xc)max/l = 0.40, about 11 % lower than the maximum."
    test = ("for every k1/k2 at r/l = 0.9, the highest contour level (multiple of 0.05) strictly below the maximum "
            "is 0.40, and it lies 11 +- 4 % below the maximum")
    if not _has(ws, rs=(0.9,)):
        return _missing("contour_below_max", claim, test)
    numbers, ok = {}, True
    for k in K_RATIOS:
        best = ws.maximum(k, 0.9)[0]
        level = round(math.ceil(best / CONTOUR - 1e-9) * CONTOUR - CONTOUR, 2) if best > 0 else 0.0
        drop = (best - level) / best if best > 0 else math.nan
        numbers[str(k)] = {"maximum": best, "contour_below": level, "drop_percent": 100 * drop}
        ok &= abs(level - 0.40) < 1e-9 and abs(100 * drop - 11.0) <= 4.0
    return ClaimResult("contour_below_max", claim, test, bool(ok), numbers)


def claim_figure5_examples(ws: Workspace) -> ClaimResult:
    claim = ("For r/l = 0.9: phi1 = 10, phi2 = 25 is limited near xc/l = 0.40 by the deflection limit; "
             "phi1 = 25, phi2 = 40 near xc/l = 0.40 by incomplete closure.")
    test = ("for every k1/k2 at r/l = 0.9: (10, 25) has |(xc)max - 0.40| <= 0.05 and outcome just outside "
            "deflection_limit; (25, 40) the same with incomplete_closure")
    if not _has(ws, rs=(0.9,)) or not all(d in ws.panel(k, 0.9) for k in K_RATIOS for d in ((10.0, 25.0), (25.0, 40.0))):
        return _missing("figure5_examples", claim, test, ws, ((10.0, 25.0), (25.0, 40.0)))
    numbers, ok = {}, True
    for k in K_RATIOS:
        panel = ws.panel(k, 0.9)
        for design, expected in (((10.0, 25.0), Outcome.DEFLECTION_LIMIT), ((25.0, 40.0), Outcome.INCOMPLETE_CLOSURE)):
            w = panel[design]
            good = abs(w.value - 0.40) <= 0.05 + 1e-9 and w.outcome_beyond is expected
            ok &= good
            numbers[f"k={k:g} ({design[0]:g}, {design[1]:g})"] = {
                "xc_max": w.xc_max, "outcome_beyond": w.outcome_beyond.value if w.outcome_beyond else None,
                "expected": expected.value, "holds": good}
    return ClaimResult("figure5_examples", claim, test, bool(ok), numbers)


def _in_tip_region(p1, p2) -> bool:
    return 25 < p1 < 45 and 25 < p2 < 65


def claim_failure_modes_vs_k(ws: Workspace) -> ClaimResult:
    claim = ("Failure modes barely change with k1/k2 except for 25 < phi1 < 45 and 25 < phi2 < 65, where first "
             "contact is at the tip and a stiffer base joint keeps the tip sticking until the deflection limit.")
    test = ("at r/l = 0.9: outside that region, >= 80 % of designs have the same outcome just outside the workspace "
            "at all three k1/k2; inside it, >= 80 % have first contact at the tip (k1/k2 = 10) and >= 50 % switch "
            "from incomplete_closure at k1/k2 = 0.1 to deflection_limit at 10")
    if not _has(ws, rs=(0.9,)):
        return _missing("failure_modes_vs_k", claim, test)
    panels = {k: ws.panel(k, 0.9) for k in K_RATIOS}
    designs = [d for d in panels[1.0] if all(d in p and p[d].complete for p in panels.values())]
    outside = [d for d in designs if not _in_tip_region(*d)]
    inside = [d for d in designs if _in_tip_region(*d)]
    same = sum(len({panels[k][d].outcome_beyond for k in K_RATIOS}) == 1 for d in outside)
    tip = sum(panels[10.0][d].first_contact_beyond is ContactSite.TIP for d in inside)
    switch = sum(panels[0.1][d].outcome_beyond is Outcome.INCOMPLETE_CLOSURE
                 and panels[10.0][d].outcome_beyond is Outcome.DEFLECTION_LIMIT for d in inside)
    f_same = same / len(outside) if outside else math.nan
    f_tip = tip / len(inside) if inside else math.nan
    f_switch = switch / len(inside) if inside else math.nan
    ok = f_same >= 0.8 and f_tip >= 0.8 and f_switch >= 0.5
    return ClaimResult("failure_modes_vs_k", claim, test, bool(ok),
                       {"outside_designs": len(outside), "outside_same_share": f_same,
                        "inside_designs": len(inside), "inside_tip_first_share": f_tip,
                        "inside_switch_share": f_switch})


def claim_best_fail_incomplete(ws: Workspace) -> ClaimResult:
    claim = "The failure mode of the best designs is incomplete closure."
    test = (f"at r/l = 0.9, over the optimum regions (within {OPTIMUM_BAND} of the maximum) of the three k1/k2 "
            "panels, more than half of the designs fail just outside their workspace by incomplete_closure")
    if not _has(ws, rs=(0.9,)):
        return _missing("best_fail_incomplete", claim, test)
    counts, total = {}, 0
    for k in K_RATIOS:
        panel = ws.panel(k, 0.9)
        for d in optimum_region(ws, k, 0.9):
            o = panel[d].outcome_beyond
            label = o.value if o is not None else "error"
            counts[label] = counts.get(label, 0) + 1
            total += 1
    share = counts.get(Outcome.INCOMPLETE_CLOSURE.value, 0) / total if total else math.nan
    return ClaimResult("best_fail_incomplete", claim, test, bool(share > 0.5),
                       {"outcomes_beyond": counts, "designs": total, "incomplete_share": share})


def claim_small_insensitive(ws: Workspace) -> ClaimResult:
    claim = "Small objects (r/l = 0.1) are insensitive to design."
    test = ("for every k1/k2, at least half of the designs lie within one contour (0.05) of the panel maximum at "
            "r/l = 0.1, and that share is larger than at r/l = 0.9")
    if not _has(ws, rs=(0.1, 0.9)):
        return _missing("small_insensitive", claim, test)
    numbers, ok = {}, True
    for k in K_RATIOS:
        shares = {}
        for r in (0.1, 0.9):
            values = _values(ws, k, r)
            best = max(values.values())
            shares[str(r)] = sum(v >= best - CONTOUR - 1e-9 for v in values.values()) / len(values)
        numbers[str(k)] = shares
        ok &= shares["0.1"] >= 0.5 and shares["0.1"] > shares["0.9"]
    return ClaimResult("small_insensitive", claim, test, bool(ok), {"share_within_0.05_of_max": numbers})


def claim_near_optimum(ws: Workspace) -> ClaimResult:
    claim = ("Near-optimum overall: phi1 = 25, phi2 = 45 deg with k1/k2 = 0.1; phi1 can vary across about 30 deg "
             "with little effect in that case.")
    test = (f"at k1/k2 = 0.1: (25, 45) lies in the r/l = 0.9 optimum region (within {OPTIMUM_BAND} of the maximum) "
            "and within 0.05 of the r/l = 0.5 maximum; at phi2 = 45, r/l = 0.9 the phi1 values around 25 whose "
            "(xc)max is within 0.05 of (25, 45)'s span at least 25 deg")
    if not _has(ws, ks=(0.1,), rs=(0.5, 0.9)) or (25.0, 45.0) not in ws.panel(0.1, 0.9):
        return _missing("near_optimum", claim, test, ws, ((25.0, 45.0),))
    p9, p5 = ws.panel(0.1, 0.9), ws.panel(0.1, 0.5)
    here9, here5 = p9[(25.0, 45.0)].value, p5[(25.0, 45.0)].value
    max9, max5 = ws.maximum(0.1, 0.9)[0], ws.maximum(0.1, 0.5)[0]
    row = {p1: w.value for (p1, p2), w in p9.items() if p2 == 45.0 and w.complete}
    lo = hi = 25.0
    step = ws.grid.phi_step_deg
    while lo - step in row and abs(row[lo - step] - here9) <= CONTOUR + 1e-9:
        lo -= step
    while hi + step in row and abs(row[hi + step] - here9) <= CONTOUR + 1e-9:
        hi += step
    ok = here9 >= max9 - OPTIMUM_BAND - 1e-9 and here5 >= max5 - CONTOUR - 1e-9 and hi - lo >= 25.0
    return ClaimResult("near_optimum", claim, test, bool(ok),
                       {"xc_max_r0.9": here9, "max_r0.9": max9, "xc_max_r0.5": here5, "max_r0.5": max5,
                        "phi1_range_deg": [lo, hi], "phi1_span_deg": hi - lo})


CLAIMS: tuple[Callable[[Workspace], ClaimResult], ...] = (
    claim_max_independent_of_k, claim_phi1_breadth, claim_region_shrinks_and_moves, claim_contour_below_max,
    claim_figure5_examples, claim_failure_modes_vs_k, claim_best_fail_incomplete, claim_small_insensitive,
    claim_near_optimum,
)


def evaluate(ws: Workspace) -> list[ClaimResult]:
    """Every problem.md section 6 claim on one workspace."""
    return [c(ws) for c in CLAIMS]
