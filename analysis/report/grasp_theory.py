"""The grasp section's comparisons with theory and with the readings (problem.md section 8), per stopping rule.

Over every finger grasp test of the held scans (each trial's row keeps the
tests of its touching fingers): the engine's rigid verdict against the closure
LP on the engine's own closed contacts, every disagreement classed
(:func:`evaluation.verdict_agreement`); the critical-friction test's cases
(:func:`evaluation.critical_friction_cases`) with the engine's holds at 0.8 mu*
and 1.25 mu* where the engine ran them; the rank correlation of the compliant
strength with the Ferrari-Canny epsilon; each closure reading's accuracy as a
prediction of the held grasps (:func:`evaluation.reading_predictions`); and
the mirror statistics. Theory is solved once per grasp and shared.
"""

from __future__ import annotations

import html
import math

from compliant_grasp.analysis.evaluation.grasp_agreement import theories, verdict_agreement
from compliant_grasp.analysis.evaluation.grasp_friction import (
    critical_friction_cases, score_critical_friction, strength_correlation,
)
from compliant_grasp.analysis.evaluation.grasp_readings import mirror_statistics, reading_predictions
from compliant_grasp.models import Ending, GraspResult, Status

from .grasp import STOP_TEXT



def _pre(lines) -> str:
    return "<pre>" + html.escape("\n".join(lines)) + "</pre>"


def compare(tests: list[GraspResult], friction_holds=None, captured=None) -> tuple[str, dict]:
    """(HTML, numbers) of every comparison over one stopping rule's finger grasp tests.

    friction_holds: a function (tests, cases) -> (cases run, holds at mu_low, holds at mu_high), one hold per case
        run, or None (the cases are then counted, not scored).
    captured: per test, whether its push captured (the readings' predictions; default: it ended two-point).
    """
    theory = theories(tests)
    agreement = verdict_agreement(tests, theory)
    cases = critical_friction_cases(tests, theory)
    rho = strength_correlation(tests, "ferrari_canny", theory)
    readings = reading_predictions(tests, captured=captured)
    mirror = mirror_statistics(tests)
    parts = [_pre(agreement.lines())]
    numbers = {"verdict_agreement": agreement.to_json() | {"share": agreement.share},
               "strength_correlation": rho.__dict__, "readings": readings.to_json(),
               "mirror": mirror.__dict__ | {"match_share": mirror.match_share},
               "critical_friction": {"cases": len(cases)}}
    if friction_holds is not None and cases:
        run, low, high = friction_holds(tests, cases)
        score = score_critical_friction(run, low, high)
        parts.append(f"<p>Critical-friction test on the first {len(run)} of {len(cases)} grasps with "
                     "0.05 &lt;= mu* &lt;= 2 (the rigid hold rerun on the same closed grasp at 0.8 mu* and "
                     "1.25 mu*):</p>" + _pre(score.lines()))
        numbers["critical_friction"] = score.to_json() | {"cases": len(cases), "run": len(run),
                                                          "share": score.share}
    else:
        parts.append(f"<p>Critical-friction test: {len(cases)} grasps have 0.05 &lt;= mu* &lt;= 2; the engine's rigid "
                     "holds at 0.8 mu* and 1.25 mu* were not run for this page.</p>")
    parts.append(f"<p>{html.escape(rho.line())}.</p>")
    parts.append("<p>Closure readings on the capture contacts as predictions of the engine's grasps (acc: accuracy, "
                 "FS: false successes, FF: false failures):</p>" + _pre(readings.lines()))
    parts.append(f"<p>{html.escape(mirror.line())}.</p>")
    return "".join(parts), numbers


def theory_section(d, friction_holds=None) -> tuple[str, dict]:
    """(HTML, numbers) of the comparisons for each stopping rule of a GraspData with finger grasp tests."""
    parts, numbers = [], {}
    for rule, scans in d.scans.items():
        pairs = [(t, t.finger.value in g.record.get("pushed_on", ())) for g in scans.tests if g.tested and g.ok
                 for t in g.tests() if t.status is Status.OK and (rule != "two_point" or t.push_ending is Ending.TWO_POINT)]
        if not pairs:
            continue
        tests = [t for t, _ in pairs]
        # a capture pushed on is still the reading's capture: its prediction is judged by the grasp made after it
        captured = [on or t.push_ending is Ending.TWO_POINT for t, on in pairs]
        body, numbers[rule] = compare(tests, friction_holds, captured)
        parts.append(f"<h3>Physics against theory and the readings: {html.escape(STOP_TEXT[rule])} "
                     f"({len(tests):,} finger grasp tests)</h3>{body}")
    return "".join(parts), {"theory": numbers}


def headline(numbers: dict) -> list[str]:
    """One line per stopping rule: the agreement, the correlation and the best reading for form."""
    out = []
    for rule, n in numbers.get("theory", {}).items():
        share = n["verdict_agreement"].get("share")
        rho = n["strength_correlation"].get("rho")
        out.append(f"{rule}: rigid verdict = theory {100 * share:.1f} %, strength-FC rho "
                   f"{rho if rho is None or not math.isfinite(rho) else round(rho, 3)}")
    return out
