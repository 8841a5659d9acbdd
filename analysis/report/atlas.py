"""The report's disagreement-atlas section: every (class, mechanism) entry with its count, designs, mechanism,
experiment and the share of it the experiment moves (:mod:`..studies.atlas`), read from the store's atlas table.

The section and ``summary.json``'s ``atlas`` entry appear when the store holds atlas experiment trials
(``compliant-grasp atlas`` runs them); the report itself simulates nothing, and an entry whose experiment
trials the table lacks says so.
"""

from __future__ import annotations

from compliant_grasp.analysis.evaluation.workspace import Scans
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.atlas_table import AtlasTable
from compliant_grasp.analysis.studies.atlas import run_atlas
from compliant_grasp.analysis.studies.atlas_summary import atlas_json

from .sections import esc, table


def stored_atlas(store: ResultStore, analytic: Scans | None, engine: Scans | None) -> dict | None:
    """The atlas from the store's experiment trials (nothing simulated), or None without atlas trials."""
    if analytic is None or engine is None or AtlasTable(store).count() == 0:
        return None
    found, experiments, runner = run_atlas(store, analytic, engine, simulate=False)
    return atlas_json(found, experiments, runner.simulated)


def _pct(v) -> str:
    return "&ndash;" if v is None else f"{100 * v:.0f} %"


def _levels(r: dict) -> str:
    parts = []
    for lv in r["levels"]:
        arrow = "predicted" if lv["toward"] else "control"
        extra = ""
        if "control" in lv:
            c = lv["control"]
            extra = f"; moves {c['moved']} of {c['run']} agreeing controls"
        parts.append(f"{esc(lv['level'])} ({arrow}): {lv['moved']} of {lv['run']} moved{extra}")
    if r.get("note"):
        parts.append(esc(r["note"]))
    return "<br>".join(parts)


def _flag(r: dict) -> str:
    flag = "unexplained" if r["unexplained"] else ("explained" if r["explained"] else "partly explained")
    flag += "; fragile (the control direction moves as many)" if r["fragile"] else ""
    return flag if r["complete"] else f"{flag} (experiment not fully run)"


def idealisation_sentence(atlas: dict) -> str:
    """The verdict's sentence on where the analytic reference is the idealisation ('' where no experiment shows it)."""
    if not atlas["idealisations"]:
        return ""
    named = "; ".join(f"{i['idealisation']} ({i['mechanism']}, {_pct(i['share_moved'])} moved)"
                      for i in atlas["idealisations"])
    return (f" The disagreement atlas shows where the analytic reference is the idealisation and the engine the "
            f"more detailed model: {named} (problem.md section 7.9).")


def atlas_html(atlas: dict) -> str:
    """The atlas section: the table, the totals against the targets, the idealisations, the engine errors."""
    rows = [[esc(r["stratum"]), esc(f"{r['analytic']} / {r['engine']}"), esc(r["mechanism_text"]), r["count"],
             r["designs"], r["sample_size"], _levels(r), _pct(r["share_moved"]), _pct(r["controls_moved_share"]),
             _flag(r)] for r in atlas["entries"]]
    headers = ["stratum", "analytic / engine", "mechanism", "trials", "designs", "sample", "experiment",
               "share moved", "agreeing controls moved", "flag"]
    share = atlas["share_non_degenerate_explained"]
    parts = ['<h2 id="atlas">The disagreement atlas</h2>',
             f"<p>Every disagreeing matched trial ({atlas['disagreeing_trials']:,}; "
             f"{atlas['disagreeing_non_degenerate']:,} off the degenerate designs) in its class (analytic outcome "
             "against engine outcome, per stratum) and mechanism. Each experiment changes the parameter that controls "
             "the mechanism both ways on a deterministic sample of the entry's trials; a trial moves when its engine "
             "outcome becomes the analytic one (for a design perturbation: when both backends agree at the perturbed "
             "design; for an engine error: when the error is gone). <b>share moved</b> is the predicted direction's "
             "best level; <b>agreeing controls moved</b> is the share of agreeing trials of the same designs whose "
             "engine outcome that level changes. Off the degenerate designs "
             f"{atlas['non_degenerate_in_explained_entries']:,} of {atlas['disagreeing_non_degenerate']:,} disagreeing "
             f"trials ({_pct(share)}) lie in entries an "
             f"experiment moves by at least {_pct(atlas['explained_at'])} (target {_pct(atlas['target_share'])}). "
             f"Engine cost of the experiments: {atlas['engine_substeps']:.3g} substeps, "
             f"{atlas['engine_wall_s']:.0f} s wall as run.</p>",
             table(headers, rows)]
    if atlas["unexplained"]:
        parts.append("<p>Unexplained (no experiment level moves any trial): "
                     f"{esc('; '.join(atlas['unexplained']))}.</p>")
    if atlas["fragile"]:
        parts.append(f"<p>Fragile (the other direction of the change moves at least as many, so the outcome tips "
                     f"either way, like a degenerate design's): {esc('; '.join(atlas['fragile']))}.</p>")
    for i in atlas["idealisations"]:
        parts.append(f"<p>Where the engine is moved to the analytic outcome by {esc(i['mechanism'])}'s experiment "
                     f"({_pct(i['share_moved'])}), the analytic reference is the idealisation: "
                     f"{esc(i['idealisation'])}.</p>")
    err = atlas["engine_errors"]
    if err:
        lv = "; ".join(f"{esc(b['level'])}: removes {b['removed']} of {b['errors_run']}, moves {b['controls_moved']} "
                       f"of {b['controls_run']} agreeing controls" for b in err["levels"])
        clean = ", ".join(err["removes_all_moves_nothing"]) or "none"
        parts.append(f"<p>Engine errors ({err['errors']}): {esc(err['mechanism'])}. {lv}. A change that removes "
                     f"every sampled error and moves no control: {esc(clean)}.</p>")
    return "\n".join(parts)
