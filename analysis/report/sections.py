"""The report's HTML pieces: tables, figures and one function per section, from :class:`.collect.ReportData`."""

from __future__ import annotations

import html
import math

from .collect import BACKENDS

def fmt(v, digits=2) -> str:
    if v is None:
        return "none"
    if isinstance(v, float):
        return "n/a" if math.isnan(v) else f"{v:.{digits}f}"
    return str(v)


def esc(text) -> str:
    return html.escape(str(text))


def table(headers, rows, cls="", raw_headers: bool = False) -> str:
    """An HTML table; cells are HTML already, headers are escaped unless raw_headers."""
    head = "".join(f"<th>{h if raw_headers else esc(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in rows)
    return scrolling(f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>')


def _cell(c) -> str:
    """A table cell: a count right-aligned with thousands separators, anything else as the HTML it is."""
    if isinstance(c, int) and not isinstance(c, bool):
        return f'<td class="num">{c:,}</td>'
    return f"<td>{c}</td>"


def scrolling(html_table: str) -> str:
    """A table inside a box that scrolls sideways, so that a wide table never widens the page."""
    return f'<div class="scroll">{html_table}</div>'


def figure_html(f) -> str:
    if f is None:
        return ""
    return (f'<figure><img src="{esc(f.png)}" alt="{esc(f.name)}"><figcaption>{esc(f.caption)} '
            f'(<a href="{esc(f.svg)}">SVG</a>)</figcaption></figure>')


def disagreements_table(largest) -> str:
    return table(
        ["phi1 [deg]", "phi2 [deg]", "k1/k2", "r/l", "(xc)max analytic", "(xc)max engine", "difference",
         "outcome beyond, analytic", "outcome beyond, engine"],
        [[fmt(d.phi1_deg, 0), fmt(d.phi2_deg, 0), fmt(d.k_ratio, 1), fmt(d.r, 1), fmt(d.xc_max[0]),
          fmt(d.xc_max[1]), fmt(d.difference), esc(d.outcome_beyond[0]), esc(d.outcome_beyond[1])]
         for d in largest])


def verdict_cell(v, short: bool = False) -> str:
    cls = {True: "holds", False: "fails", None: "na"}[v]
    text = ({True: "yes", False: "no", None: "n/e"} if short else
            {True: "holds", False: "does not hold", None: "not evaluable"})[v]
    return f'<span class="{cls}">{text}</span>'


def best_reading_html(study) -> str:
    if not study:
        return ""
    lines = []
    for b in BACKENDS:
        mine = [r for r in study if r.backend == b]
        if not mine:
            continue
        best = max(r.holds for r in mine)
        winners = [r for r in mine if r.holds == best]
        names = ", ".join(f"{r.reading.name}/{r.policy.value}/{r.fingers.value}" for r in winners[:6])
        lines.append(f"{esc(b)}: at most {best} of {len(mine[0].claims)} claims hold, under {esc(names)}"
                     + (" and others" if len(winners) > 6 else ""))
    return ("<p>Reading study (a reading chosen because it fits is a finding, not a default): "
            + "; ".join(lines) + ".</p>")


def num(v) -> str:
    """A number for reading: 3 significant digits (integers and non-numbers as they are)."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return "n/a" if math.isnan(v) else f"{v:.3g}"
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def evidence_text(value) -> str:
    """A claim's numbers as ``key: value`` text (HTML-escaped): a dict one entry per line, a nested dict as
    ``key (inner key: value, ...)``, sequences in parentheses, numbers to 3 significant digits."""

    def flat(v, sep=", ") -> str:
        if isinstance(v, dict):
            return sep.join(f"{num(k)} ({flat(x)})" if isinstance(x, dict) else f"{num(k)}: {flat(x)}"
                            for k, x in v.items())
        if isinstance(v, (list, tuple)):
            return "(" + ", ".join(flat(x) for x in v) + ")"
        return num(v)

    if isinstance(value, dict):
        return "<br>".join(f"{esc(k)}: {esc(flat(v, '; '))}" for k, v in value.items())
    return esc(flat(value))


def claim_labels(claims) -> list[str]:
    """Short column labels C1, C2, ... for the claims, in their order."""
    return [f"C{i + 1}" for i in range(len(claims))]


def claims_legend(claims) -> str:
    """The legend of the short claim labels: label, the claim's text and its id."""
    items = "".join(f"<li><b>{lab}</b> ({esc(c.id)}): {esc(c.claim)}</li>"
                    for lab, c in zip(claim_labels(claims), claims))
    return f"<ol class='legend'>{items}</ol>"


def _reading_cells(r) -> list[str]:
    return [esc(r.backend), esc(r.policy.value), esc(r.reading.name), esc(r.fingers.value.replace("_", " "))]


def study_html(study, agreement) -> str:
    """The reading study as two tables that fit the page: the per-panel maxima of (xc)max, then the claims
    (short labels C1..Cn, the claim's text on hover and in the legend below)."""
    if not study:
        return "<p>No stored trials.</p>"
    panels = list(study[0].maxima)
    claims = study[0].claims
    labels = claim_labels(claims)
    reading = ["backend", "link 1", "closure", "fingers"]
    max_rows = []
    for r in study:
        cells = _reading_cells(r)
        for p in panels:
            v, where = r.maxima[p]
            at = " ".join(f"({a:g},{b:g})" for a, b in where[:2]) + (" ..." if len(where) > 2 else "")
            cells.append(f"{fmt(v)}<br><small>{esc(at)}</small>")
        max_rows.append(cells)
    maxima = table(reading + [f"k1/k2 {k:g}<br>r/l {r:g}" for k, r in panels], max_rows, "study", raw_headers=True)
    claim_rows = []
    for r in study:
        cells = _reading_cells(r) + [f"{100 * r.complete_share:.0f} %", f"{r.holds}/{len(r.claims)}"]
        a = agreement.get((r.policy, r.reading.name, r.fingers))
        cells.append(fmt(100 * a.share_002, 0) + " %" if a is not None and a.designs else "n/a")
        cells += [verdict_cell(c.verdict, short=True) for c in r.claims]
        claim_rows.append(cells)
    heads = reading + ["scans complete", "claims holding", "(xc)max within 0.02"] + [
        f"<abbr title='{esc(c.claim)}'>{lab}</abbr>" for lab, c in zip(labels, claims)]
    verdicts = table(heads, claim_rows, "study", raw_headers=True)
    return ("<p>Maxima of (xc)max [l] per panel, with up to two of the designs (phi1, phi2) [deg] where each "
            "lies:</p>" + maxima + "<p>The paper's claims under each reading (columns C1 to "
            f"C{len(claims)}, listed below; yes: holds, no: does not hold, n/e: not evaluable):</p>" + verdicts
            + claims_legend(claims))


def convergence_html(conv, quick: bool = False) -> str:
    if not conv:
        why = ("the quick run leaves the engine's convergence study out" if quick else "not in this store")
        return (f"<p>Convergence evidence: {why} (<code>compliant-grasp validate</code> on the paper's grid runs "
                "it once and caches it as <code>convergence.json</code> next to the store).</p>")
    rows = []
    for key, steps in conv.get("verdict", {}).items():
        for s in steps:
            rows.append([esc(key), esc(s["from"]), esc(s["to"]), esc(s["outcomes_equal"]),
                         fmt(s["max_angle_change_deg"], 3), esc(s["converged"])])
    chosen, defaults = conv.get("chosen", {}), conv.get("defaults", {})
    pick = (f"<p>Chosen by the rule (the coarsest level from which every further halving changes no outcome and "
            f"moves th1, th2 by less than 0.5 deg): push speed {esc(chosen.get('push_speed'))} l/s, time step "
            f"{esc(chosen.get('timestep'))} s (halved at {esc(chosen.get('timestep_at_push_speed'))} l/s). Defaults used by this run: push speed {esc(defaults.get('push_speed'))} "
            f"l/s, time step {esc(defaults.get('timestep'))} s.</p>") if chosen else ""
    return ("<p>Convergence: a fixed set of trials rerun while halving the push speed and, at the push speed in use "
            f"(the default), the time step (trials phi1, phi2, k1/k2, r/l, xc: {esc(conv.get('trials'))}).</p>"
            + table(["halving", "from", "to", "outcomes equal", "max angle change [deg]", "converged"], rows) + pick
            + certificate_html(conv.get("speed_certificate")))


def certificate_html(cert) -> str:
    """The push-speed and time-step certificate on a sub-grid (whole xc scans per setting), when it was run."""
    if not cert:
        return ("<p>Push-speed and time-step certificate on a sub-grid: not run for this store (<code>compliant-grasp "
                "convergence --grid-step 15</code>).</p>")
    g = cert["grid"]
    yes = lambda ok: esc("yes" if ok else "no")  # noqa: E731
    rows = [[esc(p["halved"]), f"{p['from'][0]:g} l/s, {p['from'][1]:g} s", f"{p['to'][0]:g} l/s, {p['to'][1]:g} s",
             p["cells"], p["changed"], p["changed_beyond_one_step"], fmt(p["max_change"], 2), yes(p["certified"]),
             p.get("changed_beyond_one_step_off_degenerate_edge", "-"),
             yes(p["certified_off_degenerate_edge"]) if "certified_off_degenerate_edge" in p else "-"]
            for p in cert["pairs"]]
    runs = "; ".join(f"{r['push_speed']:g} l/s at {r['timestep']:g} s: "
                     f"{r.get('stored_trials', r['trials_run'])} trials, {r.get('stored_errors', r['errors'])} errors"
                     for r in cert.get("runs", []))
    return (f"<p>Push-speed and time-step certificate: every cell of the {g['phi_step_deg']:g}-degree sub-grid "
            f"(k1/k2 {esc(g['k_ratios'])}, r/l {esc(g['radii'])}) scanned in the engine at each setting; a setting is "
            f"certified when halving it moves no (xc)max by more than one xc step ({g['xc_step']:g} l). The speed is "
            f"halved first, then the time step at the chosen speed, the coarsest from which every further halving is "
            f"certified: {chosen(cert, 'certified', 'chosen_speed')} over every cell; off the degenerate edges "
            f"(phi1 = 0 or phi2 = 0: the straight finger's knee bifurcation flips its branch with any perturbation, "
            f"the speed among them) {chosen(cert, 'certified_off_degenerate_edge', 'chosen_speed_off_degenerate_edge')}."
            f" Runs: {esc(runs)}.</p>"
            + table(["halved", "from", "to", "cells", "(xc)max changed", "by more than one step",
                      "largest change [l]", "certified", "by more than one step, off the degenerate edges",
                      "certified off the degenerate edges"], rows))


def chosen(cert: dict, verdict: str, key: str) -> str:
    """The certificate's chosen speed under one verdict, saying so when no speed halving certified."""
    if key not in cert:
        return "-"
    speed_pairs = [p for p in cert["pairs"] if p["halved"] == "push_speed"]
    if any(p.get(verdict) for p in speed_pairs):
        return f"{cert[key]:g} l/s"
    return f"none (no speed halving is certified; the rule falls back to the slowest speed run, {cert[key]:g} l/s)"


def videos_html(videos) -> str:
    if not videos:
        return "<p>No videos were made in this run (the report alone does not render them).</p>"
    if videos.get("status") != "ok":
        return f"<p>Videos: {esc(videos.get('status'))}: {esc(videos.get('message', ''))}</p>"
    items = "".join(f"<li><a href='{esc(e['file'])}'>{esc(e['name'])}</a>: {esc(e['design'])}, {esc(e['object'])}</li>"
                    for e in videos.get("entries", []) if e.get("file"))
    sheet = (f"<figure><img src='{esc(videos['contact_sheet'])}' alt='contact sheet'><figcaption>Final frames of "
             "the sample videos (engine finger, analytic ghost).</figcaption></figure>"
             if videos.get("contact_sheet") else "")
    missing = videos.get("missing_classes") or []
    return f"<ul>{items}</ul>{sheet}" + (f"<p>No example found for: {esc(', '.join(missing))}.</p>" if missing else "")
