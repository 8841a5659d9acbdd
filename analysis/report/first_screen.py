"""The report's first screen: the answer in plain words, the rule it applies, and the reading it used.

One sentence per stratum with its figures and whether it passes the rule (stated where it is applied),
the paper's optimum design in each backend (or why this grid cannot show it), the paper's claims per backend,
and one line naming the reading. Numbers: counts with thousands separators, shares as percentages with one
decimal, lengths in l with two decimals.
"""

from __future__ import annotations

from compliant_grasp.analysis.evaluation import GOOD_OUTCOMES, GOOD_XC, reproduced

from .collect import OPTIMUM, ReportData
from .sections import best_reading_html, esc

PAPER_OPTIMUM_XC = 0.45  # the paper's maximum at r/l 0.9 (its 0.40 contour lies about 11 % below it)


def pct(v: float) -> str:
    return "n/a" if v != v else f"{100 * v:.1f} %"


def length(v) -> str:
    return "none" if v is None else f"{v:.2f} l"


def rule_sentence() -> str:
    return (f"A stratum counts as reproduced where trial outcomes agree on at least {100 * GOOD_OUTCOMES:.0f} % of "
            f"its matched trials and (xc)max agrees within 0.02 l on at least {100 * GOOD_XC:.0f} % of its designs.")


def _stratum_sentence(s) -> str:
    verdict = "reproduced" if reproduced(s) else "not reproduced"
    shares = (f"outcomes agree on {pct(s.outcome_agreement)} of {s.matched:,} matched trials"
              + (f", (xc)max within 0.02 l on {pct(s.share_002)} of {s.designs:,} designs (within 0.01 l: "
                 f"{pct(s.share_001)})" if s.designs else ", no design's (xc)max decided here"))
    return f"<li><b>{esc(s.description[0].upper() + s.description[1:])}</b>: {shares}: <b>{verdict}</b>.</li>"


def optimum_sentence(d: ReportData) -> str:
    """The paper's optimum design's (xc)max in each backend, or why this grid does not hold that design."""
    phi1, phi2, k, r = OPTIMUM
    named = f"the paper's optimum design (phi1 {phi1:g} deg, phi2 {phi2:g} deg, k1/k2 {k:g}, r/l {r:g})"
    on_grid = (phi1 % d.grid.phi_step_deg == 0 and phi2 % d.grid.phi_step_deg == 0 and k in d.grid.k_ratios
               and r in d.grid.radii)
    if not on_grid:
        off = [f"{a:g} deg" for a in (phi1, phi2) if a % d.grid.phi_step_deg] or [f"k1/k2 {k:g} or r/l {r:g}"]
        return (f"<p>{named[0].upper() + named[1:]} is not on this grid ({' and '.join(dict.fromkeys(off))} not on "
                f"its phi step of {d.grid.phi_step_deg:g} deg), so its (xc)max and the claims that rest on it are not "
                f"evaluable here; the figures that draw it use the nearest grid design.</p>")
    values = []
    for b, ws in d.default.items():
        cell = ws.cells.get(OPTIMUM)
        values.append(f"{esc(b)} {length(cell.xc_max) if cell is not None and cell.complete else 'not swept'}")
    return (f"<p>(xc)max of {named}: {', '.join(values)}; the paper gives about {PAPER_OPTIMUM_XC:.2f} l.</p>")


def claims_sentence(d: ReportData) -> str:
    parts = [f"{esc(b)}: {sum(c.verdict is True for c in cs)} of {len(cs)} hold, "
             f"{sum(c.verdict is False for c in cs)} do not, {sum(c.verdict is None for c in cs)} not evaluable"
             for b, cs in d.claims.items()]
    return f"<p>The paper's claims under this reading: {'; '.join(parts)} (<a href='#claims'>why</a>).</p>"


def reading_line(d: ReportData) -> str:
    rule = d.strata.jam_rule if d.strata is not None else "snap"
    return (f"<p class='reading'>Reading used: closure {esc(d.reading.name)}, link1_policy push, fingers "
            f"{esc(d.fingers.value)}, analytic jam_rule {esc(rule)} (the engine's finger is physical under either "
            f"rule; problem.md sections 2 to 4).</p>")


def verdict_html(d: ReportData) -> str:
    """The verdict box that opens the report."""
    parts = [f"<p class='head'>{esc(d.head)}</p>"]
    if d.strata is not None:
        parts.append(f"<p>{rule_sentence()}</p><ul>"
                     + "".join(_stratum_sentence(s) for s in d.strata.strata if s.matched or s.designs) + "</ul>")
        if d.conf is not None and d.agreement is not None:
            parts.append(f"<p>All strata together: outcomes agree on {pct(d.conf.agreement)} of {d.conf.total:,} "
                         f"matched trials, (xc)max within 0.02 l on {pct(d.agreement.share_002)} of "
                         f"{d.agreement.designs:,} designs.</p>")
    else:
        parts.append(f"<p>{esc(d.explanation)}</p>")
    parts.append(optimum_sentence(d))
    parts.append(claims_sentence(d))
    parts.append(best_reading_html(d.study))
    parts.append(reading_line(d))
    return f'<div class="verdict" id="verdict">{"".join(parts)}</div>'
