"""The report's implementation comparison: MuJoCo Warp against the C engine and the analytic solver.

Shown when the store holds rows of both engine implementations (``engine``,
the C engine, and ``mjwarp``; see docs/mjwarp.md). The numbers are
:func:`studies.implementations.compare_implementations` on the report's grid
under the default reading: per stratum, outcome agreement over matched trials
and (xc)max agreement over designs, then every MJWarp-vs-C outcome difference
with the float32 experiment's verdict (:mod:`studies.float32_flips`: the C
engine rerun with the object one float32 step away; its trials are the only
ones this section simulates) and every (xc)max difference with its class.
"""

from __future__ import annotations

from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.studies.float32_flips import run_c_engine
from compliant_grasp.analysis.studies.implementations import compare_implementations, holds_both_implementations
from compliant_grasp.models import SweepGrid
from compliant_grasp.sim import mjwarp

from .sections import esc, fmt, table

NAMES = {"mjwarp": "MJWarp", "engine": "C engine", "analytic": "analytic"}
CLASS_TEXT = {"float32": "float32 (the C engine flips the same way with xc or the start height one float32 step "
                         "away)",
              "engine_error": "engine error on one side, not reproduced one float32 step away",
              "unexplained": "unexplained (the C engine keeps its outcome, or ends differently, at every nudge)",
              "not_tested": "not tested"}


def _pct(part: int, whole: int) -> str:
    return f"{part:,} of {whole:,} ({100 * part / whole:.1f} %)" if whole else "none"


def _strata_table(study: dict) -> str:
    rows = []
    for p in study["pairs"]:
        for s in p["strata"]:
            rows.append([f"{NAMES[p['first']]} vs {NAMES[p['second']]}", esc(s["stratum"].replace("_", "-")),
                         s["matched_trials"], _pct(s["agreeing"], s["matched_trials"]), s["designs_compared"],
                         _pct(s["xc_max_equal"], s["designs_compared"]), _pct(s["within_0.02"], s["designs_compared"])])
    return table(["pair", "stratum", "matched trials", "outcomes equal", "designs", "(xc)max equal",
                  "(xc)max within 0.02"], rows)


def _cell(c) -> str:
    return f"{c[0]:g}/{c[1]:g}, k1/k2 {c[2]:g}, r/l {c[3]:g}"


def _flips_table(flips: list[dict]) -> str:
    if not flips:
        return "<p>No matched trial differs in outcome.</p>"
    nudged = lambda f, a, b: esc(" / ".join(f.get("c_nudged", {}).get(k, "-") for k in (a, b)))
    return table(["design", "xc", "stratum", "MJWarp", "C engine", "C, xc - / + 1 step",
                  "C, start height - / + 1 step", "C's scan edge", "explanation"],
                 [[esc(_cell(f["cell"])), fmt(f["xc"]), esc(f["stratum"].replace("_", "-")), esc(f[mjwarp.BACKEND]),
                   esc(f["engine"]), nudged(f, "xc-1", "xc+1"), nudged(f, "y0-1", "y0+1"),
                   "yes" if f["at_scan_edge"] else "no", esc(f["explanation"])] for f in flips])


def _designs_table(designs: list[dict]) -> str:
    if not designs:
        return "<p>Every compared design has the same (xc)max in both implementations.</p>"
    return table(["design", "(xc)max MJWarp", "(xc)max C engine", "flipped trials (xc)", "deciding flip (xc)",
                  "explanation"],
                 [[esc(_cell([d["phi1_deg"], d["phi2_deg"], d["k_ratio"], d["r"]])), fmt(d["xc_max"][0]),
                   fmt(d["xc_max"][1]), esc(", ".join(f"{x:g}" for x in d["flips"]) or "-"),
                   fmt(d["deciding_flip"]), esc(d["explanation"])] for d in designs])


def _analytic_html(vs: dict) -> str:
    own = vs["mjwarp_only"]
    text = (f"<p>MJWarp against the analytic solver: {vs['shared_with_c'] + len(own):,} matched trials differ in "
            f"outcome; the C engine differs from the analytic solver in the same way on {vs['shared_with_c']:,} of "
            f"them (the engine's differences, in the main comparison above), and {len(own):,} are MJWarp's own"
            f"{':' if own else '.'}</p>")
    if own:
        text += table(["design", "xc", "MJWarp", "analytic", "C engine"],
                      [[esc(_cell(o["cell"])), fmt(o["xc"]), esc(o[mjwarp.BACKEND]), esc(o["analytic"]),
                        esc(o["engine"] or "-")] for o in own])
    return text


def _summary_html(study: dict) -> str:
    s = study["summary"]
    nd, xc = s["non_degenerate_outcomes"], s["xc_max"]
    by = ", ".join(f"{n} {esc(k)}" for k, n in s["flips_by_explanation"].items() if n) or "none"
    return (f"<p>MJWarp's outcomes equal the C engine's on {_pct(nd['agreeing'], nd['matched'])} matched "
            f"non-degenerate trials; (xc)max is equal in {_pct(xc['equal'], xc['designs'])} designs. Outcome "
            f"differences by explanation: {by}.</p>")


def implementations_html(study: dict) -> str:
    """The section's HTML from a comparison (:func:`compare_implementations`)."""
    loaded = ", ".join(f"{NAMES[b]} {n:,}" for b, n in study["stored_trials_loaded"].items())
    classes = "".join(f"<li><b>{esc(k)}</b>: {esc(v)}</li>" for k, v in CLASS_TEXT.items())
    return "\n".join([
        "<h2 id='implementations'>MuJoCo Warp against the C engine</h2>",
        "<p>The engine's pushes run on MuJoCo's two implementations of one physics: the C engine and MuJoCo Warp "
        "(MJWarp, float32; docs/mjwarp.md), on the same trials (closure="
        f"{esc(study['closure'])}, fingers={esc(study['fingers'])}, link1_policy={esc(study['link1_policy'])}; "
        f"trials in the scans: {loaded}). Strata as in the stratified verdict.</p>",
        _strata_table(study), _summary_html(study),
        "<h3>Every outcome difference between MJWarp and the C engine</h3>",
        "<p>Each flipped trial is rerun in the C engine at its own start state (the control) and with the object's "
        "centre xc, then its start height, moved by one float32 step (2^-23 l, float32's resolution at the link "
        "length) each way. Explanation classes:</p><ul>" + classes + "</ul>",
        _flips_table(study["mjwarp_vs_c_outcome_differences"]),
        "<h3>Every (xc)max difference between MJWarp and the C engine</h3>",
        "<p>The trial at the larger of the two (xc)max succeeds in one implementation only: that flip decides the "
        "difference, and its class is the design's.</p>",
        _designs_table(study["mjwarp_vs_c_xc_max_differences"]),
        _analytic_html(study["mjwarp_vs_analytic"]),
    ])


def implementations_section(store: ResultStore, grid: SweepGrid, run_c=run_c_engine) -> tuple[str, dict | None]:
    """(HTML, the comparison for ``summary.json``), or ("", None) unless the store holds both implementations."""
    if not holds_both_implementations(store):
        return "", None
    study = compare_implementations(store, grid, run_c=run_c)
    return implementations_html(study), study
