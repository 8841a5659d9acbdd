"""Friction and strength of the engine's grasps judged by theory: the critical-friction test and the rank
correlation of the compliant strength with the Ferrari-Canny epsilon.

- :func:`critical_friction_cases` picks the closed grasps whose LP critical
  friction mu* lies in [0.05, 2] and names the two friction coefficients the
  engine's rigid hold is to be run at (0.8 mu* and 1.25 mu*, on the same
  closed state); :func:`score_critical_friction` scores what the engine found:
  the hold must let go at 0.8 mu* and hold at 1.25 mu*. Near mu* the cones
  barely hold the grasp's internal force, so the holds are run with the
  grip's preload kept (``GraspOptions.force_preload`` > 0) and a test force well below it
  (docs/grasp_theory.md has the measurement).
- :func:`strength_correlation`: Spearman's rho of the compliant hold's
  strength (the minimum over directions) with the Ferrari-Canny epsilon (or
  its zero-torque slice, ``force_ball``) on the closed contacts.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

from compliant_grasp.models import GraspResult, GraspTheory, HoldResult

from .grasp_agreement import judged, label, theories

MU_RANGE = (0.05, 2.0)  # the grasps the test applies to: mu* in this range [-]
BELOW, ABOVE = 0.8, 1.25  # the hold must fail at BELOW mu* and hold at ABOVE mu*


@dataclass(frozen=True)
class FrictionCase:
    """One grasp of the critical-friction test.

    index: the grasp's position in the result list; mu_star: the LP's least mu
    for force closure [-]; mu_low, mu_high: the friction coefficients the rigid hold is run at.
    """

    index: int
    label: str
    mu_star: float
    mu_low: float
    mu_high: float


def critical_friction_cases(results: Sequence[GraspResult], theory: Sequence[GraspTheory | None] | None = None,
                            mu_range: tuple[float, float] = MU_RANGE, below: float = BELOW,
                            above: float = ABOVE) -> list[FrictionCase]:
    """The judged grasps with mu_range[0] <= mu* <= mu_range[1], and the mu to run each rigid hold at."""
    theory = theories(results) if theory is None else theory
    cases = []
    for i in judged(results):
        t = theory[i]
        if mu_range[0] <= t.critical_mu <= mu_range[1]:
            star = t.critical_mu
            cases.append(FrictionCase(i, label(results[i]), star, below * star, above * star))
    return cases


def held_everywhere(hold: HoldResult | bool | None) -> bool | None:
    """Whether a rigid hold with friction held in every direction (None: the engine failed)."""
    if hold is None or isinstance(hold, bool):
        return hold
    return all(hold.held_force)


@dataclass(frozen=True)
class FrictionRow:
    """One case scored: held at mu_low and at mu_high (None: engine error); passed as theory says.

    cause: '' when passed; else 'held_below' (held at 0.8 mu*), 'let_go_above'
    (let go at 1.25 mu*) or 'error'.
    """

    case: FrictionCase
    held_low: bool | None
    held_high: bool | None
    passed: bool
    cause: str


@dataclass(frozen=True)
class FrictionScore:
    """The critical-friction test over its cases: passed of scored (errors apart), causes of the failures."""

    rows: tuple[FrictionRow, ...]
    scored: int
    passed: int
    errors: int
    causes: dict

    @property
    def share(self) -> float:
        return self.passed / self.scored if self.scored else math.nan

    def lines(self) -> list[str]:
        out = [f"critical friction: {self.passed} of {self.scored} grasps as theory says "
               f"({100 * self.share:.1f} %), {self.errors} engine errors"]
        out += [f"  {c}: {n}" for c, n in self.causes.items()]
        out += [f"  {r.case.label}: mu* {r.case.mu_star:.3g}, held at 0.8 mu* {r.held_low}, at 1.25 mu* "
                f"{r.held_high} ({r.cause})" for r in self.rows if r.cause and r.cause != "error"]
        return out

    def to_json(self) -> dict:
        return {"scored": self.scored, "passed": self.passed, "errors": self.errors, "causes": self.causes,
                "failures": [{"index": r.case.index, "label": r.case.label, "mu_star": r.case.mu_star,
                              "held_low": r.held_low,
                              "held_high": r.held_high, "cause": r.cause} for r in self.rows if r.cause]}


def score_critical_friction(cases: Sequence[FrictionCase], holds_low: Sequence[HoldResult | bool | None],
                            holds_high: Sequence[HoldResult | bool | None]) -> FrictionScore:
    """Score the engine's rigid holds at each case's mu_low and mu_high (one entry per case, in order).

    An entry is a HoldResult of the hold run at that mu (its force test is
    read), a bool (held in every direction) or None (the engine failed).
    """
    if not (len(cases) == len(holds_low) == len(holds_high)):
        raise ValueError(f"score_critical_friction needs one hold per case at each mu; got {len(cases)} cases, "
                         f"{len(holds_low)} and {len(holds_high)} holds")
    rows = []
    for case, lo, hi in zip(cases, holds_low, holds_high):
        low, high = held_everywhere(lo), held_everywhere(hi)
        if low is None or high is None:
            rows.append(FrictionRow(case, low, high, False, "error"))
            continue
        cause = "held_below" if low else "" if high else "let_go_above"
        rows.append(FrictionRow(case, low, high, not cause, cause))
    errors = sum(r.cause == "error" for r in rows)
    causes = Counter(r.cause for r in rows if r.cause and r.cause != "error")
    return FrictionScore(tuple(rows), len(rows) - errors, sum(r.passed for r in rows), errors,
                         dict(sorted(causes.items())))


@dataclass(frozen=True)
class StrengthCorrelation:
    """Spearman's rank correlation of the compliant strength with a theory metric.

    metric: 'ferrari_canny' or 'force_ball'; n: grasps ranked; held_to_max:
    grasps held up to max_force (strength inf, ranked top, tied); rho, pvalue:
    scipy.stats.spearmanr's (NaN with fewer than 3 grasps or no spread).
    """

    metric: str
    n: int
    held_to_max: int
    rho: float
    pvalue: float

    def line(self) -> str:
        return (f"Spearman rho of compliant strength with {self.metric}: {self.rho:.3f} (p = {self.pvalue:.2g}, "
                f"n = {self.n}, {self.held_to_max} held to max_force)")


METRICS = ("ferrari_canny", "force_ball")


def strength_correlation(results: Sequence[GraspResult], metric: str = "ferrari_canny",
                         theory: Sequence[GraspTheory | None] | None = None) -> StrengthCorrelation:
    """Spearman's rho of each judged grasp's strength_min with the theory metric on its closed contacts."""
    if metric not in METRICS:
        raise ValueError(f"metric={metric!r} is not valid; choose one of: {', '.join(METRICS)}")
    from scipy.stats import spearmanr

    theory = theories(results) if theory is None else theory
    pairs = [(results[i].hold.strength_min, getattr(theory[i], metric)) for i in judged(results)
             if not math.isnan(results[i].hold.strength_min)]
    capped = sum(math.isinf(s) for s, _ in pairs)
    if len(pairs) < 3:
        return StrengthCorrelation(metric, len(pairs), capped, math.nan, math.nan)
    top = max((s for s, _ in pairs if math.isfinite(s)), default=0.0) + 1.0  # inf ranks above every finite strength
    strength = [s if math.isfinite(s) else top for s, _ in pairs]
    res = spearmanr(strength, [m for _, m in pairs])
    return StrengthCorrelation(metric, len(pairs), capped, float(res.statistic), float(res.pvalue))
