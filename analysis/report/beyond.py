"""The report's "beyond the paper" sections, from the studies' JSON files saved next to the store.

Each study is run by its own command and saved beside the store (as the
engine's convergence study is): ``sensitivity.json`` (``compliant-grasp
sensitivity``), ``optimum.json`` (``compliant-grasp optimum``),
``friction.json`` and ``width.json`` (``compliant-grasp study friction|width``).
:func:`beyond_sections` draws their figures into the report folder and returns
the HTML and the numbers for ``summary.json``; a study not run yet is named
with the command that runs it. Nothing is solved here.
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

from . import beyond_figures
from .sections import scrolling

FILES = {"sensitivity": "sensitivity.json", "optimum": "optimum.json", "friction": "friction.json",
         "width": "width.json"}
COMMANDS = {"sensitivity": "compliant-grasp sensitivity", "optimum": "compliant-grasp optimum",
            "friction": "compliant-grasp study friction", "width": "compliant-grasp study width"}


def _e(text) -> str:
    return html.escape(str(text))


def _f(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}" if isinstance(v, float) else _e(v)


def _table(headers, rows) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return scrolling(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def _figure(f) -> str:
    return (f'<figure><img src="{_e(f.png)}" alt="{_e(f.name)}"><figcaption>{_e(f.caption)} '
            f'(<a href="{_e(f.svg)}">SVG</a>)</figcaption></figure>')


def load(store_path) -> dict:
    """The saved studies next to the store: name -> JSON (absent when not run)."""
    folder = Path(str(store_path)).parent if str(store_path) != ":memory:" else None
    out = {}
    if folder is None:
        return out
    for key, name in FILES.items():
        path = folder / name
        if path.exists():
            out[key] = json.loads(path.read_text())
    # further optimum runs (e.g. optimum_margin5.json from --margin-deg 5) join the optimum section
    for path in sorted(folder.glob("optimum_*.json")):
        out.setdefault("optimum", {"studies": []})["studies"] += json.loads(path.read_text())["studies"]
    return out


def _missing(key) -> str:
    return f"<p>Not run yet: <code>{_e(COMMANDS[key])}</code> saves it next to the store.</p>"


def _sensitivity_html(s: dict, figs: list) -> str:
    subset = s.get("subset_text") or f"subset '{s['subset']}'"
    factors = "; ".join(f"{k}: {', '.join(map(str, v))}" for k, v in (s.get("factors") or {}).items())
    parts = [f"<p>Validation {_e(subset)}; {_e(s['design'])} design"
             + (f" over the factors ({_e(factors)}; the baseline is the driver's default)" if factors else "")
             + f", closure={_e(s['closure'])}, "
             f"fingers={_e(s['fingers'])}; {len(s['results'])} settings, "
             f"{sum(r.get('booked_trials', 0) for r in s['results'])} engine trials simulated in "
             f"{sum(r.get('booked_wall_s', 0.0) for r in s['results']):.0f} s over all runs, {s['wall_s']:.0f} s "
             "for the last run (trials already stored are not rerun). Ranked by outcome agreement, then median "
             "and worst (xc)max error. Cost figures were measured on a shared machine.</p>"]
    parts.append("<p>Measures: <i>outcome agreement</i>, the share of the engine's trials whose outcome equals the "
                 "analytic one at the same xc; <i>(xc)max error</i>, |engine - analytic| per cell (no success counts "
                 "as 0; a <i>censored</i> cell's engine edge lies beyond the scan window, its error is a lower "
                 "bound); <i>tip creep</i>, how far the engine's tip moves in the world while the analytic tip "
                 "sticks (a sticking tip does not move), and the largest joint-angle gap to the analytic path "
                 "there; <i>overshoot</i>, how far phi1 + th1 went below 0 when a push ended at the deflection "
                 "limit; <i>cost</i>, simulation substeps and wall seconds per trial.</p>")
    if s.get("recommended"):
        parts.append(f"<p><b>Recommended setting: {_e(s['recommended'])}</b>: {_e(s['why'])}.</p>")
    rows = []
    for r in s["results"]:
        name = f"<b>{_e(r['name'])}</b>" if r["name"] == s.get("recommended") else _e(r["name"])
        rows.append([name, r["trials"], _f(r["agreement"]), _f(r["xc_error_median"]), _f(r["xc_error_worst"]),
                     r["censored"], r["errors"], _f(r["creep_median"], 4), _f(r["creep_worst"], 4),
                     _f(r["path_gap_deg_worst"], 2), _f(r["overshoot_deg_median"], 3), _f(r["overshoot_deg_worst"], 3),
                     _f(r["steps_per_trial"], 0), _f(r["wall_s_per_trial"], 3),
                     "yes" if r["name"] in s["pareto"] else ""])
    parts.append(_table(["setting", "trials", "outcome agreement", "(xc)max error median [l]", "worst [l]",
                         "censored cells", "engine errors", "tip creep median [l]", "worst [l]",
                         "path gap worst [deg]", "overshoot median [deg]", "worst [deg]", "substeps / trial",
                         "wall s / trial", "Pareto"], rows))
    if s.get("refused"):
        parts.append(f"<p>{len(s['refused'])} settings of the design were never run: their time step cannot resolve "
                     "the model (problem.md section 7.7), so the engine options refuse them: "
                     + "; ".join(f"{_e(x['setting'])}" for x in s["refused"][:12])
                     + (" ..." if len(s["refused"]) > 12 else "") + ".</p>")
    parts.extend(_figure(f) for f in figs)
    return "".join(parts)


def _optimum_html(o: dict, fig) -> str:
    rows = []
    for p in o["panels"]:
        c, g, paper, sw, eng = p["continuous"], p["grid_best"], p["paper"], p["sweet"], p.get("engine") or {}
        if p["found"]:
            short = 100 * (1 - paper["xc_max_fine"] / c["xc_max_fine"]) if c["xc_max_fine"] else math.nan
            opt = f"({c['phi1_deg']:.1f}, {c['phi2_deg']:.1f}): {c['xc_max_fine']:.4f}"
        else:
            short, opt = math.nan, "no success"
        ev = lambda k: _f((eng.get(k) or {}).get("xc_max"), 2)  # noqa: E731
        rows.append([f"{p['k_ratio']:g}", f"{p['r']:g}", f"{g['xc_max']:.2f} at "
                     + ", ".join(f"({a:g}, {b:g})" for a, b in g["designs"][:4])
                     + (" ..." if len(g["designs"]) > 4 else ""),
                     opt, f"{paper['xc_max']:.2f} / {paper['xc_max_fine']:.4f}", _f(short, 1),
                     f"{ev('continuous')} / {ev('grid')} / {ev('paper')}",
                     f"{sw['designs']} ({sw['area_deg2']:g} deg^2)",
                     f"{_f(sw['phi1_range'][0], 0)}-{_f(sw['phi1_range'][1], 0)}",
                     f"{_f(sw['phi2_range'][0], 0)}-{_f(sw['phi2_range'][1], 0)}",
                     f"{_f(sw['phi1_span_at_phi2'][0], 0)} (phi2 = {_f(sw['phi1_span_at_phi2'][1], 0)})"])
    margin = o["settings"].get("margin_deg", 0.0)
    head = (f"<h4>closure={_e(o['closure'])}, link1_policy={_e(o['link1_policy'])}, fingers={_e(o['fingers'])}, "
            f"mu={o['mu']:g}" + (f", phi1 and phi2 >= {margin:g} deg" if margin else "") + "</h4>"
            f"<p>{o['seconds']:.0f} s, of which engine confirmation {o['engine_seconds']:.0f} s"
            + ("" if o["engine_seconds"] else " (not run for this reading)") + ".</p>")
    table = _table(["k1/k2", "r/l", "grid maximum (5 deg)", "continuous optimum (phi1, phi2) [deg]: (xc)max [l]",
                    "paper (25, 45): scan / fine", "paper short of optimum [%]",
                    "engine (xc)max: continuous / grid / paper", "sweet spot (90 %)", "phi1 range [deg]",
                    "phi2 range [deg]", "phi1 span on the optimum's row [deg]"], rows)
    return head + table + (_figure(fig) if fig else "")


def _friction_html(f: dict, fig) -> str:
    mus = [float(m) for m in f["mus"]]
    changes = {float(m): v for m, v in f["changes"].items()}
    rows = [[f"{m:g}", changes[m]["designs"], _f(changes[m]["mean_abs"]), _f(changes[m]["max_abs"]),
             _f(changes[m]["share_within"]), changes[m]["outcome_beyond_changed"]] for m in mus]
    low = min(mus)
    c = changes[low]
    panels = {float(m): {(p["k_ratio"], p["r"]): p["max"] for p in v} for m, v in f["panels"].items()}
    ref = panels[float(f["reference_mu"])]
    shift = max(abs(panels[m][key] - ref[key]) for m in mus for key in ref)
    finding = (f"<p><b>Finding:</b> the nine panels' maxima of (xc)max move by at most {shift:.3f} l over "
               f"mu = {', '.join(f'{m:g}' for m in mus)}; design by design, from mu={f['reference_mu']:g} down to mu={low:g}, "
               f"{100 * (c['share_within'] or 0):.0f} % of designs keep (xc)max within {f['agree_within']:g} l "
               f"(mean change {_f(c['mean_abs'])} l, largest {_f(c['max_abs'])} l). The paper's remark that "
               f"friction barely changes the workspace "
               + ("holds on this grid" if (c["share_within"] or 0) >= 0.9 else "does not hold on this grid")
               + " (test: at least 90 % of designs within 0.02 l at the lowest mu).</p>")
    largest = c.get("largest") or []
    lrows = [[f"{d['phi1_deg']:g}", f"{d['phi2_deg']:g}", f"{d['k_ratio']:g}", f"{d['r']:g}", _f(d["xc_max"], 2),
              _f(d["xc_max_reference"], 2), _e(d["outcome_beyond"]), _e(d["outcome_beyond_reference"])]
             for d in largest]
    return (f"<p>Analytic, closure={_e(f['reading'])}, fingers={_e(f['fingers'])}; {_e(f['grid'])}.</p>" + finding
            + _table(["mu", "designs", f"mean |change| vs mu={f['reference_mu']:g} [l]", "largest [l]",
                      f"share within {f['agree_within']:g} l", "outcome beyond changed"], rows)
            + (f"<p>Largest changes at mu={low:g}:</p>" + _table(
                ["phi1", "phi2", "k1/k2", "r/l", f"(xc)max at mu={low:g}", f"at mu={f['reference_mu']:g}",
                 "outcome beyond", "outcome beyond (reference)"], lrows) if lrows else "")
            + (_figure(fig) if fig else ""))


def _width_html(w: dict, fig) -> str:
    rows = []
    for p in w["panels"]:
        link, width = p["link"], p["width"]
        fmt = lambda ds: ", ".join(f"({a:g}, {b:g})" for a, b in ds[:3]) + (" ..." if len(ds) > 3 else "")  # noqa: E731
        rows.append([f"{link['k_ratio']:g}", f"{link['r']:g}", f"{_f(link['max'], 2)} at {fmt(link['at'])}",
                     f"{_f(width['max'], 2)} at {fmt(width['at'])}"])
    moved = [p for p in w["panels"] if p["width"]["at"] and p["link"]["at"]
             and not set(map(tuple, p["width"]["at"])) & set(map(tuple, p["link"]["at"]))]
    phi1 = sorted({d[0] for p in w["panels"] for d in p["width"]["at"]})
    finding = (f"<p><b>Finding:</b> per unit width, the optimum moves away from the link-length optimum in "
               f"{len(moved)} of {len(w['panels'])} panels, to phi1 = {', '.join(f'{a:g}' for a in phi1)} deg: a "
               "narrow grasper (small reach) still captures an object whose centre lies well outside its own "
               "width, since the object's radius reaches the fingers, so the measure favours narrow graspers "
               "the more the larger the object.</p>")
    return (f"<p>Analytic, closure={_e(w['reading'])}, fingers={_e(w['fingers'])}, mu={w['mu']:g}; {_e(w['grid'])}. "
            "The grasper's overall rest width is W = 2 reach (the outermost x of each rest finger); the capture "
            "width 2 (xc)max per unit W is (xc)max / reach.</p>" + finding
            + _table(["k1/k2", "r/l", "optimum of (xc)max / l", "optimum of (xc)max / reach"], rows)
            + (_figure(fig) if fig else ""))


def beyond_sections(store_path, out_dir) -> tuple[str, dict, list]:
    """(HTML of the sections, their numbers for summary.json, the figures written into out_dir)."""
    out = Path(out_dir)
    studies = load(store_path)
    figs = []
    parts = ["<h2 id='beyond'>Beyond the paper</h2>"]

    parts.append("<h3 id='sensitivity'>Engine-setting sensitivity</h3>")
    if "sensitivity" in studies:
        f = beyond_figures.sensitivity_figure(studies["sensitivity"], out, "sensitivity")
        figs.append(f)
        parts.append(_sensitivity_html(studies["sensitivity"], [f]))
    else:
        parts.append(_missing("sensitivity"))

    parts.append("<h3 id='optimum'>Continuous design optimum</h3>")
    if "optimum" in studies:
        for i, o in enumerate(studies["optimum"]["studies"]):
            f = beyond_figures.optimum_figure(o, out, f"optimum_{i}")
            figs.append(f)
            parts.append(_optimum_html(o, f))
    else:
        parts.append(_missing("optimum"))

    parts.append("<h3 id='friction'>Friction study</h3>")
    if "friction" in studies:
        f = beyond_figures.friction_figure(studies["friction"], out, "friction")
        figs.append(f)
        parts.append(_friction_html(studies["friction"], f))
    else:
        parts.append(_missing("friction"))

    parts.append("<h3 id='width'>Workspace per unit grasper width</h3>")
    if "width" in studies:
        f = beyond_figures.width_figure(studies["width"], out, "width_normalised")
        figs.append(f)
        parts.append(_width_html(studies["width"], f))
    else:
        parts.append(_missing("width"))

    summary = {k: _summary(k, v) for k, v in studies.items()}
    return "".join(parts), summary, figs


def _summary(key: str, study: dict) -> dict:
    """The headline numbers of a study for summary.json (the full JSON stays next to the store)."""
    if key == "sensitivity":
        return {"subset": study["subset"], "design": study["design"], "recommended": study["recommended"],
                "why": study["why"], "pareto": study["pareto"],
                "ranked": [{k: r[k] for k in ("name", "agreement", "xc_error_median", "xc_error_worst",
                                              "creep_median", "overshoot_deg_worst", "steps_per_trial",
                                              "wall_s_per_trial")} for r in study["results"]]}
    if key == "optimum":
        return {"studies": [{"closure": o["closure"], "panels": [
            {"k_ratio": p["k_ratio"], "r": p["r"], "continuous": p["continuous"], "grid_best": p["grid_best"],
             "paper": p["paper"], "sweet": p["sweet"], "engine": p.get("engine")} for p in o["panels"]]}
            for o in study["studies"]]}
    if key == "friction":
        return {"reading": study["reading"], "grid": study["grid"],
                "changes": {m: {k: v for k, v in c.items() if k != "largest"} for m, c in study["changes"].items()}}
    return {"reading": study["reading"], "grid": study["grid"],
            "panels": [{"k_ratio": p["link"]["k_ratio"], "r": p["link"]["r"], "link_max": p["link"]["max"],
                        "link_at": p["link"]["at"], "width_max": p["width"]["max"], "width_at": p["width"]["at"]}
                       for p in study["panels"]]}
