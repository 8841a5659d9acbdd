"""The validation report: ``index.html`` (figures next to it) and ``summary.json``, from the store.

It opens with the verdict (does the engine reproduce the analytic mechanics,
and which of the paper's claims hold on each side), then the agreement
statistics, the figures, the engine options and convergence evidence, the
reading study and the claims table. Nothing is solved again except the six
path-overlay trials, rerun at full path resolution (the store keeps decimated
paths) on the analytic solver when it is importable (an engine push takes
minutes on its own, so the engine's overlays are its stored, decimated paths).
"""

from __future__ import annotations

import html
import json
import math
from datetime import datetime, timezone
from pathlib import Path

from compliant_grasp.models import (
    ClosureReading, ContactSite, FingerDesign, FingersOption, GraspObject, Link1Policy, NotBuiltError, Outcome,
    Scenario, SweepGrid,
)

from . import figures
from .beyond import beyond_sections
from .claims import evaluate
from .compare import LABELS, confusion, non_degenerate, xc_max_agreement
from .reading_study import reading_study, threshold_curves
from .store import ResultStore
from .workspace import Scans, load_scans, workspace

BACKENDS = ("analytic", "engine")
OPTIMUM = (25.0, 45.0, 0.1, 0.9)


def _fmt(v, digits=2) -> str:
    if v is None:
        return "none"
    if isinstance(v, float):
        return "n/a" if math.isnan(v) else f"{v:.{digits}f}"
    return str(v)


def _e(text) -> str:
    return html.escape(str(text))


def _verdict(agreement, conf, claims_by_backend) -> tuple[str, str]:
    """(headline, explanation) of the whole run."""
    if agreement is None or not agreement.designs:
        return ("No verdict on the engine: the store holds no comparable trials of both backends.",
                "Run `compliant-grasp validate` to sweep both backends.")
    s2, s1, oa = agreement.share_002, agreement.share_001, conf.agreement
    if s2 >= 0.9 and oa >= 0.95:
        head = "The engine reproduces the analytic quasi-static mechanics on this grid."
    elif s2 >= 0.6 and oa >= 0.8:
        head = "The engine partly reproduces the analytic quasi-static mechanics on this grid."
    else:
        head = "The engine does not reproduce the analytic quasi-static mechanics on this grid."
    held = "; ".join(f"{b}: {sum(c.verdict is True for c in cs)} of {len(cs)} of the paper's claims hold"
                     for b, cs in claims_by_backend.items())
    text = (f"(xc)max agrees within 0.02 for {100 * s2:.1f} % of {agreement.designs} designs (within 0.01: "
            f"{100 * s1:.1f} %); trial outcomes agree on {100 * oa:.1f} % of {conf.total} matched trials "
            f"(closure={conf.reading}, fingers={conf.fingers}). Under that default reading, {held}.")
    return head, text


def _overlay_cases(scans: dict[str, Scans], default: dict) -> list[dict]:
    """The six representative trials: (title, design cell, xc) picked from the analytic workspace."""
    ws = default.get("analytic")
    a = scans.get("analytic")
    if ws is None or a is None:
        return []
    picks = []

    def at(cell, where):
        w = ws.cells.get(cell)
        if w is None:
            return None
        xc = w.xc_max if where == "max" else w.xc_beyond
        return None if xc is None else xc

    for title, cell, where in (("paper optimum (25, 45), k1/k2 0.1, r/l 0.9, at (xc)max", OPTIMUM, "max"),
                               ("Figure 5 example (10, 25), k1/k2 0.1, r/l 0.9, just outside", (10.0, 25.0, 0.1, 0.9), "beyond"),
                               ("Figure 5 example (25, 40), k1/k2 0.1, r/l 0.9, just outside", (25.0, 40.0, 0.1, 0.9), "beyond"),
                               ("tip-sticking region (35, 45), k1/k2 10, r/l 0.9, just outside", (35.0, 45.0, 10.0, 0.9), "beyond"),
                               ("small object (25, 45), k1/k2 0.1, r/l 0.1, at (xc)max", (25.0, 45.0, 0.1, 0.1), "max")):
        xc = at(cell, where)
        if xc is not None:
            picks.append((title, cell, xc))
    link1 = [(c, xc, t) for c, trials in a.cells.items() if c[2] == 1.0 and c[3] == 0.5
             for xc, t in trials.items() if t.right.first_contact is ContactSite.LINK1 and t.right.travel > 0.05]
    if link1:
        c, xc, _ = sorted(link1, key=lambda z: (z[0], -z[1]))[len(link1) // 2]
        picks.append((f"link-1 first contact ({c[0]:g}, {c[1]:g}), k1/k2 1, r/l 0.5, xc {xc:g}", c, xc))
    return [{"title": t, "cell": c, "xc": xc} for t, c, xc in picks]


def _overlay_results(cases: list[dict], scans: dict[str, Scans], reading, rerun: bool,
                     store: ResultStore) -> list[dict]:
    """Fill each case with both backends' deciding finger: the analytic one rerun at full resolution when
    asked and possible, the engine's (and otherwise the analytic's) from the store."""
    specs = [(FingerDesign(c["cell"][0], c["cell"][1], c["cell"][2]), GraspObject(c["cell"][3], c["xc"]), Scenario())
             for c in cases]
    runs = {}
    try:
        if not rerun:
            raise NotBuiltError("reruns not requested")
        from . import solver

        runs["analytic"] = [solver.run_trial(*s) for s in specs]
    except (ImportError, NotBuiltError):
        pass
    out = []
    for i, c in enumerate(cases):
        case = {"title": c["title"]}
        finger = None
        for b in BACKENDS:
            t = runs[b][i] if b in runs else None
            if t is None and b in scans:
                stored = scans[b].trial(c["cell"], c["xc"])
                stored = store.get(stored.key) if stored is not None else None  # with its (decimated) paths
                t = stored.trial() if stored is not None else None
            if t is None:
                continue
            outcome, f = t.outcome_under(reading, FingersOption.INDEPENDENT)
            finger = finger or f
            case[b] = t.right if finger.value == "right" else t.left
            case[b + "_outcome"] = "error" if outcome is None else outcome.value
        out.append(case)
    return out


def gallery_examples(store: ResultStore, grid: SweepGrid) -> dict:
    """{Outcome: (design, obj)} for the videos: per outcome, a trial of the analytic sweep at r/l = 0.9."""
    scans = load_scans(store, "analytic", grid)
    ws = workspace(scans)
    out = {}
    r = 0.9 if 0.9 in grid.radii else grid.radii[-1]
    for (p1, p2, k, rr), w in sorted(ws.cells.items()):
        if rr != r or not w.complete:
            continue
        design = FingerDesign(p1, p2, k)
        if w.outcome_beyond is not None and w.outcome_beyond not in out and w.xc_beyond is not None:
            out[w.outcome_beyond] = (design, GraspObject(r, w.xc_beyond))
        if Outcome.SUCCESS not in out and w.xc_max is not None and p1 > 0 and p2 > 0:
            out[Outcome.SUCCESS] = (design, GraspObject(r, w.xc_max))
    return out


def _convergence(store: ResultStore) -> dict | None:
    """The engine's convergence study, cached next to the store (run once; a few dozen trials)."""
    path = Path(store.path).with_name("convergence.json") if store.path != ":memory:" else None
    if path is None or not path.exists():
        return None
    conv = json.loads(path.read_text())
    cert = path.with_name("speed_certificate") / "certificate.json"
    if cert.exists():
        conv["speed_certificate"] = json.loads(cert.read_text())
    return conv


def _table(headers, rows, cls="") -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _figure_html(f) -> str:
    if f is None:
        return ""
    return (f'<figure><img src="{_e(f.png)}" alt="{_e(f.name)}"><figcaption>{_e(f.caption)} '
            f'(<a href="{_e(f.svg)}">SVG</a>)</figcaption></figure>')


CSS = """
body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
.verdict{border:2px solid #0072B2;background:#eef5fb;padding:1em;border-radius:6px}
.verdict p.head{font-size:1.25em;font-weight:bold;margin:0 0 .5em}
.quick{background:#fff3cd;border:2px solid #E69F00;padding:.6em;font-weight:bold}
table{border-collapse:collapse;margin:.8em 0;font-size:.85em}
th,td{border:1px solid #bbb;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f0f0f0}td.num{text-align:right}
.holds{color:#006d2c;font-weight:bold}.fails{color:#b30000;font-weight:bold}.na{color:#777}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.85em;color:#444}
code{background:#f4f4f4;padding:0 .2em}
"""


def _disagreements_table(largest) -> str:
    return _table(
        ["phi1 [deg]", "phi2 [deg]", "k1/k2", "r/l", "(xc)max analytic", "(xc)max engine", "difference",
         "outcome beyond, analytic", "outcome beyond, engine"],
        [[_fmt(d.phi1_deg, 0), _fmt(d.phi2_deg, 0), _fmt(d.k_ratio, 1), _fmt(d.r, 1), _fmt(d.xc_max[0]),
          _fmt(d.xc_max[1]), _fmt(d.difference), _e(d.outcome_beyond[0]), _e(d.outcome_beyond[1])]
         for d in largest])


def _verdict_cell(v) -> str:
    cls = {True: "holds", False: "fails", None: "na"}[v]
    text = {True: "holds", False: "does not hold", None: "not evaluable"}[v]
    return f'<span class="{cls}">{text}</span>'


def build_report(store: ResultStore, grid: SweepGrid, out_dir, grid_label: str, summaries=(), videos=None,
                 rerun_overlays: bool = True) -> Path:
    """Write index.html, summary.json and the figures into out_dir; returns index.html's path.

    rerun_overlays: rerun the six overlay trials on the analytic solver for full-resolution paths
        (otherwise, and always for the engine, the stored decimated paths are drawn).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    reading = ClosureReading(None)
    fingers = FingersOption.INDEPENDENT
    what_ran = grid_label

    rows = {b: store.trials(b) for b in BACKENDS}
    scans = {(b, p): load_scans(store, b, grid, p, trials=rows[b]) for b in BACKENDS if rows[b] for p in Link1Policy}
    push = {b: s for (b, p), s in scans.items() if p is Link1Policy.PUSH}
    default = {b: workspace(s, reading, fingers) for b, s in push.items()}

    conf = agreement = conf_nd = agreement_nd = None
    if len(push) == 2:
        conf = confusion(push["analytic"], push["engine"], reading, fingers)
        agreement = xc_max_agreement(default["analytic"], default["engine"], n_largest=15)
        conf_nd = confusion(push["analytic"], push["engine"], reading, fingers, keep=non_degenerate)
        agreement_nd = xc_max_agreement(default["analytic"], default["engine"], n_largest=15, keep=non_degenerate)
    claims = {b: evaluate(ws) for b, ws in default.items()}
    head, explanation = _verdict(agreement, conf, claims) if conf else _verdict(None, None, claims)
    if agreement_nd is not None and agreement_nd.designs:
        explanation += (f" Leaving out the degenerate designs (phi1 = 0 or phi2 = 0, problem.md section 2 item 5): "
                        f"(xc)max within 0.02 for {100 * agreement_nd.share_002:.1f} % of {agreement_nd.designs} "
                        f"designs (within 0.01: {100 * agreement_nd.share_001:.1f} %), outcomes agree on "
                        f"{100 * conf_nd.agreement:.1f} % of {conf_nd.total} trials.")

    study = reading_study([s for s in scans.values() if s.n_trials])
    study_agreement = {}
    if len(push) == 2:
        for r in (x for x in study if x.backend == "analytic"):
            partner = next((y for y in study if y.backend == "engine" and y.policy is r.policy
                            and y.reading == r.reading and y.fingers is r.fingers), None)
            if partner is not None:
                study_agreement[(r.policy, r.reading.name, r.fingers)] = xc_max_agreement(
                    r.workspace, partner.workspace, 0)
    curves = [c for s in push.values() for c in threshold_curves(s)]

    figs = []
    top = max((w.value for ws in default.values() for w in ws.cells.values() if w.complete), default=1.0)
    for b, ws in default.items():
        figs.append(figures.figure4(ws, out, f"figure4_{b}", what_ran, vmax=top))
    if len(default) == 2:
        figs.append(figures.difference_map(default["analytic"], default["engine"], out, "figure4_difference", what_ran))
    for b, ws in default.items():
        figs.append(figures.figure5(ws, out, f"figure5_{b}", what_ran))
    cases = _overlay_results(_overlay_cases(push, default), push, reading, rerun_overlays, store)
    if cases:
        how = ("analytic overlay paths rerun at full resolution, engine paths as stored (decimated to 12 steps)"
               if rerun_overlays else "overlay paths as stored (decimated to 12 steps per finger)")
        figs.append(figures.path_overlays(cases, out, "path_overlays", f"{what_ran}; {how}"))
    opt = default.get("analytic", {}).cells.get(OPTIMUM) if "analytic" in default else None
    if opt is not None and opt.xc_max is not None:
        t = push["analytic"].trial(OPTIMUM, opt.xc_max)
        f = t.right if t is not None else None
        figs.append(figures.figure6(FingerDesign(25, 45, 0.1), 0.9, opt.xc_max,
                                    (f.theta1, f.theta2) if f is not None else None, out, "figure6", what_ran,
                                    f.travel if f is not None else None, f.first_contact_yc if f is not None else None))
    else:
        figs.append(figures.figure6(FingerDesign(25, 45, 0.1), 0.9, 0.4, None, out, "figure6", what_ran))
    threshold_fig = figures.threshold_figure(curves, out, "threshold_curves", what_ran)
    figs = [f for f in figs if f is not None]

    engine_options = json.loads(push["engine"].options) if "engine" in push and push["engine"].options else None
    convergence = _convergence(store)
    conv_fig = None
    if convergence:
        try:
            from compliant_grasp.sim.convergence import plot

            plot(convergence, out / "convergence.png")
            conv_fig = "convergence.png"
        except ImportError:
            pass

    # the beyond-the-paper studies (issue 7) are run by their own commands and saved next to the store
    beyond_html, beyond_summary, beyond_figs = beyond_sections(store.path, out)

    summary = {
        "generated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "version": store.version, "grid": grid_label, "quick": "QUICK" in grid_label,
        "store": {"path": store.path, "size_bytes": store.size_bytes(),
                  "trials": {b: len(r) for b, r in rows.items()}},
        "verdict": {"headline": head, "explanation": explanation},
        "default_reading": {"closure": reading.name, "link1_policy": "push", "fingers": fingers.value},
        "confusion": conf.to_json() if conf else None,
        "xc_max_agreement": agreement.to_json() if agreement else None,
        "confusion_non_degenerate": conf_nd.to_json() if conf_nd else None,
        "xc_max_agreement_non_degenerate": agreement_nd.to_json() if agreement_nd else None,
        "claims": {b: [c.to_json() for c in cs] for b, cs in claims.items()},
        "reading_study": [r.to_json() | ({"xc_max_share_within_0.02": study_agreement[k].share_002}
                                         if (k := (r.policy, r.reading.name, r.fingers)) in study_agreement else {})
                          for r in study],
        "threshold_curves": [c.to_json() for c in curves],
        "sweeps": [s.to_json() for s in summaries],
        "engine_options": engine_options,
        "convergence": convergence,
        "videos": videos,
        "figures": [f.to_json() for f in figs + ([threshold_fig] if threshold_fig else []) + beyond_figs],
        "beyond_the_paper": beyond_summary,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str))

    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>compliant-grasp validation report"
             f"</title><style>{CSS}</style></head><body>"]
    parts.append("<h1>compliant-grasp: does MuJoCo reproduce the compliant grasper's quasi-static mechanics?</h1>")
    if "QUICK" in grid_label or "sub-grid" in grid_label:
        parts.append(f'<p class="quick">This report was made on a {_e(grid_label)}.</p>')
    parts.append(f'<div class="verdict" id="verdict"><p class="head">{_e(head)}</p><p>{_e(explanation)}</p>'
                 f"<p>Claims of the paper under the default reading (closure=two_point, link1_policy=push, "
                 f"fingers=independent): " + "; ".join(
                     f"{_e(b)}: {sum(c.verdict is True for c in cs)} hold, {sum(c.verdict is False for c in cs)} do not, "
                     f"{sum(c.verdict is None for c in cs)} not evaluable" for b, cs in claims.items()) + ".</p>"
                 + _best_reading_html(study) + "</div>")
    parts.append(f"<p>Ran: {_e(grid_label)}. Package version {_e(store.version)}; store <code>{_e(store.path)}</code> "
                 f"({store.size_bytes() / 1e6:.1f} MB; " + ", ".join(f"{_e(b)} {len(r)} trials" for b, r in rows.items())
                 + f"). Generated {_e(summary['generated'])}.</p>")
    if summaries:
        parts.append("<h2>Sweeps of this run</h2>" + _table(
            ["backend", "link1_policy", "scans", "trials run", "skipped as stored", "reused from push", "errors", "wall [s]"],
            [[_e(s.backend), _e(s.link1_policy + (f", {s.note}" if s.note else "")), s.cells, s.trials_run, s.skipped_stored, s.reused_push, s.errors,
              f"{s.wall_s:.1f}"] for s in summaries]))

    parts.append("<h2 id='agreement'>Agreement between the backends</h2>")
    if conf:
        parts.append(f"<p>Confusion matrix of outcomes over all {conf.total} trials both backends ran "
                     f"(rows analytic, columns engine; closure={_e(conf.reading)}, link1_policy=push, "
                     f"fingers={_e(conf.fingers)}); {conf.agreeing} agree ({100 * conf.agreement:.1f} %). The engine "
                     "scans stop at their first success as the paper's scan does, so matched trials lie outside "
                     "or at the engine's workspace edge.</p>")
        parts.append(_table(["analytic \\ engine"] + list(LABELS),
                            [[f"<b>{_e(a)}</b>"] + [f'<span class="num">{conf.counts[a][b]}</span>' for b in LABELS]
                             for a in LABELS]))
        parts.append(f"<p>(xc)max agrees within 0.01 for {agreement.within_001} of {agreement.designs} designs "
                     f"({100 * agreement.share_001:.1f} %) and within 0.02 for {agreement.within_002} "
                     f"({100 * agreement.share_002:.1f} %); no success counts as 0.</p>")
        parts.append("<p>Largest disagreements:</p>" + _disagreements_table(agreement.largest))
        if agreement_nd is not None and agreement_nd.designs:
            parts.append(f"<p>Without the degenerate designs (phi1 = 0 or phi2 = 0): within 0.01 for "
                         f"{agreement_nd.within_001} of {agreement_nd.designs} designs "
                         f"({100 * agreement_nd.share_001:.1f} %), within 0.02 for {agreement_nd.within_002} "
                         f"({100 * agreement_nd.share_002:.1f} %); outcomes agree on {conf_nd.agreeing} of "
                         f"{conf_nd.total} trials ({100 * conf_nd.agreement:.1f} %). Their largest "
                         "disagreements:</p>" + _disagreements_table(agreement_nd.largest))
    else:
        parts.append("<p>Not available: the store holds the trials of one backend only.</p>")

    parts.append("<h2 id='figures'>Figures</h2>" + "".join(_figure_html(f) for f in figs))

    parts.append("<h2 id='engine'>Engine options and convergence</h2>")
    if engine_options:
        parts.append(_table(["option", "value"], [[_e(k), _e(v)] for k, v in sorted(engine_options.items())]))
    else:
        parts.append("<p>No engine trials in the store.</p>")
    parts.append(_convergence_html(convergence))
    if conv_fig:
        parts.append(f"<figure><img src='{conv_fig}' alt='convergence'><figcaption>Engine convergence: th1 (circles) "
                     "and th2 (crosses) at the end of each convergence trial against each halving level of the push "
                     "speed (left) and the time step (right), as plotted by the engine driver.</figcaption></figure>")

    parts.append("<h2 id='reading-study'>Reading study (problem.md section 3)</h2>")
    parts.append("<p>Each row reclassifies the stored pushes under one closure reading and fingers option (the "
                 "actuate policy is its own sweep). Maxima of (xc)max per panel (k1/k2, r/l), with the designs "
                 "(phi1, phi2) where they lie, and the verdicts on the paper's claims. Rows whose scans are "
                 "incomplete under that reading (the engine scans stop at the default reading's first success) "
                 "show claims as not evaluable.</p>")
    parts.append(_study_html(study, study_agreement))
    parts.append(_figure_html(threshold_fig))

    parts.append("<h2 id='claims'>The paper's claims (problem.md section 6)</h2>")
    parts.append("<p>Default reading (closure=two_point, link1_policy=push, fingers=independent). The optimum region "
                 "is the set of designs within 0.02 of a panel's maximum (xc)max.</p>")
    claim_rows = []
    for i, c in enumerate(next(iter(claims.values()), [])):
        cells = [f"<b>{_e(c.claim)}</b><br><small>test: {_e(c.test)}</small>"]
        for b in BACKENDS:
            if b in claims:
                cb = claims[b][i]
                cells.append(f"{_verdict_cell(cb.verdict)}<br><small>{_e(json.dumps(cb.numbers, default=str))}</small>")
            else:
                cells.append('<span class="na">no trials</span>')
        claim_rows.append(cells)
    parts.append(_table(["claim", "analytic", "engine"], claim_rows))

    parts.append(beyond_html)
    parts.append("<h2 id='videos'>Sample videos</h2>" + _videos_html(videos))
    parts.append("</body></html>")
    index = out / "index.html"
    index.write_text("\n".join(parts))
    return index


def _best_reading_html(study) -> str:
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
        lines.append(f"{_e(b)}: at most {best} of {len(mine[0].claims)} claims hold, under {_e(names)}"
                     + (" and others" if len(winners) > 6 else ""))
    return ("<p>Reading study (a reading chosen because it fits is a finding, not a default): "
            + "; ".join(lines) + ".</p>")


def _study_html(study, agreement) -> str:
    if not study:
        return "<p>No stored trials.</p>"
    panels = list(study[0].maxima)
    claim_ids = [c.id for c in study[0].claims]
    headers = ["backend", "link1_policy", "closure", "fingers"] + [f"k={k:g}, r={r:g}" for k, r in panels] + \
        ["scans complete", "claims holding", "xc agreement within 0.02"] + claim_ids
    rows = []
    for r in study:
        cells = [_e(r.backend), _e(r.policy.value), _e(r.reading.name), _e(r.fingers.value)]
        for p in panels:
            v, where = r.maxima[p]
            at = ", ".join(f"({a:g},{b:g})" for a, b in where[:3]) + (" ..." if len(where) > 3 else "")
            cells.append(f"{_fmt(v)}<br><small>{_e(at)}</small>")
        cells.append(f"{100 * r.complete_share:.0f} %")
        cells.append(f"{r.holds}/{len(r.claims)}")
        a = agreement.get((r.policy, r.reading.name, r.fingers))
        cells.append(_fmt(100 * a.share_002, 0) + " %" if a is not None and a.designs else "n/a")
        cells += [_verdict_cell(c.verdict) for c in r.claims]
        rows.append(cells)
    return _table(headers, rows, "study")


def _convergence_html(conv) -> str:
    if not conv:
        return ("<p>Convergence evidence: not in this store (run <code>compliant-grasp validate</code>, which runs "
                "the engine's convergence study once and caches it as <code>convergence.json</code> next to the "
                "store).</p>")
    rows = []
    for key, steps in conv.get("verdict", {}).items():
        for s in steps:
            rows.append([_e(key), _e(s["from"]), _e(s["to"]), _e(s["outcomes_equal"]),
                         _fmt(s["max_angle_change_deg"], 3), _e(s["converged"])])
    chosen, defaults = conv.get("chosen", {}), conv.get("defaults", {})
    pick = (f"<p>Chosen by the rule (the coarsest level from which every further halving changes no outcome and "
            f"moves th1, th2 by less than 0.5 deg): push speed {_e(chosen.get('push_speed'))} l/s, time step "
            f"{_e(chosen.get('timestep'))} s (halved at {_e(chosen.get('timestep_at_push_speed'))} l/s). Defaults used by this run: push speed {_e(defaults.get('push_speed'))} "
            f"l/s, time step {_e(defaults.get('timestep'))} s.</p>") if chosen else ""
    return ("<p>Convergence: a fixed set of trials rerun while halving the push speed and, at the push speed in use "
            f"(the default), the time step (trials phi1, phi2, k1/k2, r/l, xc: {_e(conv.get('trials'))}).</p>"
            + _table(["halving", "from", "to", "outcomes equal", "max angle change [deg]", "converged"], rows) + pick
            + _certificate_html(conv.get("speed_certificate")))


def _certificate_html(cert) -> str:
    """The push-speed and time-step certificate on a sub-grid (whole xc scans per setting), when it was run."""
    if not cert:
        return ("<p>Push-speed and time-step certificate on a sub-grid: not run for this store (<code>compliant-grasp "
                "convergence --grid-step 15</code>).</p>")
    g = cert["grid"]
    yes = lambda ok: _e("yes" if ok else "no")  # noqa: E731
    rows = [[_e(p["halved"]), f"{p['from'][0]:g} l/s, {p['from'][1]:g} s", f"{p['to'][0]:g} l/s, {p['to'][1]:g} s",
             p["cells"], p["changed"], p["changed_beyond_one_step"], _fmt(p["max_change"], 2), yes(p["certified"]),
             p.get("changed_beyond_one_step_off_degenerate_edge", "-"),
             yes(p["certified_off_degenerate_edge"]) if "certified_off_degenerate_edge" in p else "-"]
            for p in cert["pairs"]]
    runs = "; ".join(f"{r['push_speed']:g} l/s at {r['timestep']:g} s: "
                     f"{r.get('stored_trials', r['trials_run'])} trials, {r.get('stored_errors', r['errors'])} errors"
                     for r in cert.get("runs", []))
    return (f"<p>Push-speed and time-step certificate: every cell of the {g['phi_step_deg']:g}-degree sub-grid "
            f"(k1/k2 {_e(g['k_ratios'])}, r/l {_e(g['radii'])}) scanned in the engine at each setting; a setting is "
            f"certified when halving it moves no (xc)max by more than one xc step ({g['xc_step']:g} l). The speed is "
            f"halved first, then the time step at the chosen speed, the coarsest from which every further halving is "
            f"certified: {_chosen(cert, 'certified', 'chosen_speed')} over every cell; off the degenerate edges "
            f"(phi1 = 0 or phi2 = 0: the straight finger's knee bifurcation flips its branch with any perturbation, "
            f"the speed among them) {_chosen(cert, 'certified_off_degenerate_edge', 'chosen_speed_off_degenerate_edge')}."
            f" Runs: {_e(runs)}.</p>"
            + _table(["halved", "from", "to", "cells", "(xc)max changed", "by more than one step",
                      "largest change [l]", "certified", "by more than one step, off the degenerate edges",
                      "certified off the degenerate edges"], rows))


def _chosen(cert: dict, verdict: str, key: str) -> str:
    """The certificate's chosen speed under one verdict, saying so when no speed halving certified."""
    if key not in cert:
        return "-"
    speed_pairs = [p for p in cert["pairs"] if p["halved"] == "push_speed"]
    if any(p.get(verdict) for p in speed_pairs):
        return f"{cert[key]:g} l/s"
    return f"none (no speed halving is certified; the rule falls back to the slowest speed run, {cert[key]:g} l/s)"


def _videos_html(videos) -> str:
    if not videos:
        return "<p>No videos were made in this run (the report alone does not render them).</p>"
    if videos.get("status") != "ok":
        return f"<p>Videos: {_e(videos.get('status'))}: {_e(videos.get('message', ''))}</p>"
    items = "".join(f"<li><a href='{_e(e['file'])}'>{_e(e['name'])}</a>: {_e(e['design'])}, {_e(e['object'])}</li>"
                    for e in videos.get("entries", []) if e.get("file"))
    sheet = (f"<figure><img src='{_e(videos['contact_sheet'])}' alt='contact sheet'><figcaption>Final frames of "
             "the sample videos (engine finger, analytic ghost).</figcaption></figure>"
             if videos.get("contact_sheet") else "")
    missing = videos.get("missing_classes") or []
    return f"<ul>{items}</ul>{sheet}" + (f"<p>No example found for: {_e(', '.join(missing))}.</p>" if missing else "")
