"""The report page: ``index.html`` assembled from the collected data, the drawn figures and the sections."""

from __future__ import annotations

from compliant_grasp.analysis.evaluation import LABELS, NAMED_DESIGNS
from compliant_grasp.models import PAPER_GRID, grid_label

from .collect import BACKENDS, ReportData, engine_label
from .engine_table import engine_options_html
from .first_screen import verdict_html
from .snaps import jams_html, snaps_html, strata_html
from .sections import (
    convergence_html, disagreements_table, esc, evidence_text, figure_html, study_html, table,
    verdict_cell, videos_html,
)

CSS = """
body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222;overflow-wrap:break-word}
.scroll{overflow-x:auto;max-width:100%;margin:.8em 0}.scroll table{margin:0}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
.verdict{border:2px solid #0072B2;background:#eef5fb;padding:1em;border-radius:6px}
.verdict p.head{font-size:1.25em;font-weight:bold;margin:0 0 .5em}.verdict p.reading{font-size:.85em;color:#444}
.quick{background:#fff3cd;border:2px solid #E69F00;padding:.6em;font-weight:bold}
table{border-collapse:collapse;margin:.8em 0;font-size:.85em;max-width:100%}
table.study{font-size:.78em}table.study small{white-space:nowrap}
abbr{text-decoration:underline dotted;cursor:help}ol.legend{font-size:.85em;columns:2;column-gap:2em}ol.legend li{break-inside:avoid}
th,td{border:1px solid #bbb;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f0f0f0}td.num{text-align:right}
.holds{color:#006d2c;font-weight:bold}.fails{color:#b30000;font-weight:bold}.na{color:#777}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.85em;color:#444}
code{background:#f4f4f4;padding:0 .2em;overflow-wrap:anywhere}
"""


def threshold_note(grid) -> str:
    """Why the 0.01 and 0.02 shares are equal on a coarse xc scan ('' on a scan finer than 0.02 l).

    Both backends' (xc)max lie on the scan's grid, so two of them differ by a whole number of xc steps; with a
    step above 0.02 l the only difference within either threshold is 0.
    """
    if grid.xc_step <= 0.02 + 1e-9:
        return ""
    return (f" With this grid's xc step of {grid.xc_step:g} l, (xc)max values differ by whole steps, so both "
            "thresholds count the same designs (those with equal (xc)max): the two shares are equal by "
            "construction.")


def _by_speed(counts: dict) -> str:
    """'n trials at v l/s, m at w l/s' over the push speeds of a count."""
    parts = [f"{n:,} at {v:g} l/s" for v, n in counts.items()]
    return (parts[0].replace(" at ", " trials at ", 1) + "".join(f", {p}" for p in parts[1:])) if parts else "no trials"


def _no_curves(grid) -> str:
    """Why the reading study has no threshold curves: its named designs off the grid, or their scans not stored."""
    off = all(any(a % grid.phi_step_deg for a in design) for design in NAMED_DESIGNS)
    named = ", ".join(f"{a:g}/{b:g}" for a, b in NAMED_DESIGNS)
    why = (f"none of the paper's named designs ({named} deg) lies on this grid's phi step of "
           f"{grid.phi_step_deg:g} deg" if off else "the store lacks the named designs' whole scans")
    return f"<p>Threshold curves: none drawn, since {why}.</p>"


def render_page(d: ReportData, figs: list, threshold_fig, conv_fig: str | None, beyond_html: str, summaries,
                videos, version: str, store_path: str, size_bytes: int, generated: str, snap_figs=()) -> str:
    """The whole HTML page (a string); every number comes from ``d`` and the arguments.

    snap_figs: the figures of :mod:`.snaps` (strata, snap map, snap overlay).
    """
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>compliant-grasp validation report"
             f"</title><style>{CSS}</style></head><body>"]
    parts.append("<h1>compliant-grasp: does MuJoCo reproduce the compliant grasper's quasi-static mechanics?</h1>")
    if d.label != grid_label(PAPER_GRID):
        parts.append(f'<p class="quick">This report was made on a {esc(d.label)}. Its shares come from coarser '
                     "scans and can differ from the paper's grid's (<code>compliant-grasp validate</code>).</p>")
    parts.append(verdict_html(d))
    parts.append(f"<p>Ran: {esc(d.label)}; {esc(engine_label(d.engine_impl))}. Package version {esc(version)}; store <code>{esc(store_path)}</code> "
                 f"({size_bytes / 1e6:.1f} MB; " + ", ".join(f"{esc(b)} {len(r):,} trials" for b, r in d.rows.items())
                 + f"). Generated {esc(generated)}.</p>")
    if d.engine_speeds:
        parts.append(f"<p id='engine-scan'>The engine's scans: {esc(d.engine_scan.label())} (problem.md section 7.8). "
                     f"Its push scans in this report are made of {_by_speed(d.engine_speeds['in_push_scans'])}; "
                     f"the store holds {_by_speed(d.engine_speeds['stored'])} of the engine in all.</p>")
    if summaries:
        parts.append("<h2>Sweeps of this run</h2>" + table(
            ["backend", "link1_policy", "scans", "trials run", "skipped as stored", "reused from push", "errors", "wall [s]"],
            [[esc(s.backend), esc(s.link1_policy + (f", {s.note}" if s.note else "")
                                  + (": none of the named designs lies on this grid" if not s.cells and "named" in s.note
                                     else "")), s.cells, s.trials_run, s.skipped_stored, s.reused_push, s.errors,
              f"{s.wall_s:.1f}"] for s in summaries]))

    parts.append("<h2 id='agreement'>Agreement between the backends</h2>")
    conf, agreement, conf_nd, agreement_nd = d.conf, d.agreement, d.conf_nd, d.agreement_nd
    if conf:
        parts.append(f"<p>Confusion matrix of outcomes over all {conf.total:,} trials both backends ran "
                     f"(rows analytic, columns engine; closure={esc(conf.reading)}, link1_policy=push, "
                     f"fingers={esc(conf.fingers)}); {conf.agreeing:,} agree ({100 * conf.agreement:.1f} %). The engine "
                     "scans stop at their first success as the paper's scan does, so matched trials lie outside "
                     "or at the engine's workspace edge.</p>")
        parts.append(table(["analytic \\ engine"] + list(LABELS),
                            [[f"<b>{esc(a)}</b>"] + [conf.counts[a][b] for b in LABELS]
                             for a in LABELS]))
        parts.append(f"<p>(xc)max agrees within 0.01 for {agreement.within_001:,} of {agreement.designs:,} designs "
                     f"({100 * agreement.share_001:.1f} %) and within 0.02 for {agreement.within_002:,} "
                     f"({100 * agreement.share_002:.1f} %); no success counts as 0.{threshold_note(d.grid)}</p>")
        parts.append("<p>Largest disagreements:</p>" + disagreements_table(agreement.largest))
        if agreement_nd is not None and agreement_nd.designs:
            parts.append(f"<p>Without the degenerate designs (phi1 = 0 or phi2 = 0): within 0.01 for "
                         f"{agreement_nd.within_001:,} of {agreement_nd.designs:,} designs "
                         f"({100 * agreement_nd.share_001:.1f} %), within 0.02 for {agreement_nd.within_002:,} "
                         f"({100 * agreement_nd.share_002:.1f} %); outcomes agree on {conf_nd.agreeing:,} of "
                         f"{conf_nd.total:,} trials ({100 * conf_nd.agreement:.1f} %). Their largest "
                         "disagreements:</p>" + disagreements_table(agreement_nd.largest))
    else:
        parts.append("<p>Not available: the store holds the trials of one backend only.</p>")

    parts.append(strata_html(d, snap_figs))
    parts.append("<h2 id='figures'>Figures</h2>" + "".join(figure_html(f) for f in figs))
    parts.append(snaps_html(d, snap_figs))
    parts.append(jams_html(d))

    parts.append("<h2 id='engine'>Engine options and convergence</h2>")
    if d.engine_impl != "c":
        parts.append(f"<p>The engine side of this report: {esc(engine_label(d.engine_impl))}. The convergence study "
                     "and the sample videos run on MuJoCo's C engine.</p>")
    parts.append(engine_options_html(d.engine_options))
    parts.append(convergence_html(d.convergence, d.quick))
    if conv_fig:
        parts.append(f"<figure><img src='{conv_fig}' alt='convergence'><figcaption>Engine convergence: th1 (circles) "
                     "and th2 (crosses) at the end of each convergence trial against each halving level of the push "
                     "speed (left) and the time step (right), from the engine's convergence study.</figcaption></figure>")

    parts.append("<h2 id='reading-study'>Reading study (problem.md section 3)</h2>")
    parts.append("<p>Each row reclassifies the stored pushes under one closure reading and fingers option (the "
                 "actuate policy is its own sweep). Maxima of (xc)max per panel (k1/k2, r/l), with the designs "
                 "(phi1, phi2) where they lie, and the verdicts on the paper's claims. Rows whose scans are "
                 "incomplete under that reading (the engine scans stop at the default reading's first success) "
                 "show claims as not evaluable.</p>")
    for rule in dict.fromkeys(r.jam_rule for r in d.study):  # one table per jam rule, each naming its rule
        rows = [r for r in d.study if r.jam_rule is rule]
        parts.append(f"<h3>jam_rule={esc(rule.value)} ({esc(', '.join(dict.fromkeys(r.backend for r in rows)))})</h3>")
        parts.append(study_html(rows, d.study_agreement if rule.value == "snap" else {}))
    parts.append(figure_html(threshold_fig) if threshold_fig is not None else _no_curves(d.grid))

    parts.append("<h2 id='claims'>The paper's claims (problem.md section 6)</h2>")
    parts.append("<p>Default reading (closure=two_point, link1_policy=push, fingers=independent). The optimum region "
                 "is the set of designs within 0.02 of a panel's maximum (xc)max.</p>")
    claim_rows = []
    for i, c in enumerate(next(iter(d.claims.values()), [])):
        cells = [f"<b>{esc(c.claim)}</b><br><small>test: {esc(c.test)}</small>"]
        for b in BACKENDS:
            if b in d.claims:
                cb = d.claims[b][i]
                why = evidence_text(cb.numbers) if cb.verdict is not None or cb.numbers else esc(cb.detail)
                cells.append(f"{verdict_cell(cb.verdict)}<br><small>{why}</small>")
            else:
                cells.append('<span class="na">no trials</span>')
        claim_rows.append(cells)
    parts.append(table(["claim", "analytic", "engine"], claim_rows))

    parts.append(beyond_html)
    parts.append("<h2 id='videos'>Sample videos</h2>" + videos_html(videos))
    parts.append("</body></html>")
    return "\n".join(parts)
