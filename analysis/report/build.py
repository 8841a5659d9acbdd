"""The validation report: ``index.html`` (figures next to it) and ``summary.json``, from the store.

It opens with the verdict (does the engine reproduce the analytic mechanics,
and which of the paper's claims hold on each side), then the agreement
statistics, the figures, the engine options and convergence evidence, the
reading study and the claims table. :func:`build_report` collects
(:mod:`.collect`), draws (:mod:`.figures`), and writes the JSON summary and
the page (:mod:`.html_page`).
"""

from __future__ import annotations

import json
from dataclasses import replace
from datetime import datetime, timezone
from pathlib import Path

from compliant_grasp.analysis.store import ResultStore, write_text_atomic
from compliant_grasp.models import EngineScan, FingerDesign, SweepGrid

from . import figures
from .atlas import atlas_html, idealisation_sentence, stored_atlas
from .beyond import beyond_sections
from .citations import link_citations, write_problem_page
from .figure4_pair import difference_steps, figure4_pair
from .collect import OPTIMUM, ReportData, collect, engine_backend, engine_label, nearest_cell
from .grasp import grasp_grid_for, grasp_section
from .grasp_theory import theory_section
from .html_page import render_page
from .implementations import implementations_section
from .snaps import snap_figures


def draw_figures(d: ReportData, out: Path) -> list:
    """Figures 4, 5, the difference map, the path overlays and Figure 6 (FigureFile list, None left out)."""
    figs = []
    impl = f"; {engine_label(d.engine_impl)}" if d.engine_impl != "c" else ""
    d = replace(d, label=f"{d.label}{impl}; jam_rule=snap (the engine swept once, under the default rule)")
    if len(d.default) == 2:
        pair = (d.default["analytic"], d.default["engine"])
        figs.append(figure4_pair(*pair, out, "figure4", d.label))
        figs.append(difference_steps(*pair, out, "figure4_difference", d.label))
    for b, ws in d.default.items() if len(d.default) == 1 else ():
        figs.append(figures.figure4(ws, out, f"figure4_{b}", d.label))
    for b, ws in d.default.items():
        figs.append(figures.figure5(ws, out, f"figure5_{b}", d.label))
    if d.cases:
        how = ("analytic overlay paths rerun at full resolution, engine paths as stored (decimated to 12 steps)"
               if d.overlays_rerun else "overlay paths as stored (decimated to 12 steps per finger)")
        figs.append(figures.path_overlays(d.cases, out, "path_overlays", f"{d.label}; {how}"))
    # Figure 6 draws the grid's design nearest to the paper's optimum, at that design's analytic (xc)max
    cell = nearest_cell(d.grid, OPTIMUM)
    named = FingerDesign(OPTIMUM[0], OPTIMUM[1], OPTIMUM[2])
    design = FingerDesign(cell[0], cell[1], cell[2])
    opt = d.default["analytic"].cells.get(cell) if "analytic" in d.default else None
    t = d.push["analytic"].trial(cell, opt.xc_max) if opt is not None and opt.xc_max is not None else None
    f = t.right if t is not None else None
    if f is not None:
        figs.append(figures.figure6(design, cell[3], opt.xc_max, (f.theta1, f.theta2), out, "figure6", d.label,
                                    f.travel, f.first_contact_yc, named=named))
    else:
        figs.append(figures.figure6(design, cell[3], 0.4, None, out, "figure6", d.label, named=named))
    return [f for f in figs if f is not None]


def summary_json(d: ReportData, store: ResultStore, figs: list, summaries, videos, beyond_summary: dict,
                 generated: str, implementations: dict | None = None) -> dict:
    """``summary.json``: the verdict and every figure of the report, machine-readable."""
    return {
        "generated": generated,
        "version": store.version, "grid": d.label, "quick": d.quick,
        "engine_impl": {"impl": d.engine_impl, "backend": engine_backend(d.engine_impl), "label": engine_label(d.engine_impl)},
        "store": {"path": store.path, "size_bytes": store.size_bytes(),
                  "trials": {b: len(r) for b, r in d.rows.items()},
                  "scan_trials": {b: s.n_trials for b, s in d.push.items()}},
        "verdict": {"headline": d.head, "explanation": d.explanation},
        "default_reading": {"closure": d.reading.name, "link1_policy": "push", "fingers": d.fingers.value},
        "confusion": d.conf.to_json() if d.conf else None,
        "xc_max_agreement": d.agreement.to_json() if d.agreement else None,
        "confusion_non_degenerate": d.conf_nd.to_json() if d.conf_nd else None,
        "xc_max_agreement_non_degenerate": d.agreement_nd.to_json() if d.agreement_nd else None,
        "claims": {b: [c.to_json() for c in cs] for b, cs in d.claims.items()},
        "reading_study": [r.to_json() | ({"xc_max_share_within_0.02": d.study_agreement[k].share_002}
                                         if (k := (r.policy, r.reading.name, r.fingers)) in d.study_agreement
                                         and r.jam_rule.value == "snap" else {})
                          for r in d.study],
        "strata": d.strata.to_json() if d.strata else None,
        "snaps": d.snaps.to_json() if d.snaps else None,
        "threshold_curves": [c.to_json() for c in d.curves],
        "sweeps": [s.to_json() for s in summaries],
        "engine_options": d.engine_options,
        "engine_scan": {**d.engine_scan.__dict__, "label": d.engine_scan.label(),
                        "trials_by_push_speed": {k: {f"{v:g}": n for v, n in c.items()}
                                                 for k, c in d.engine_speeds.items()}},
        "convergence": d.convergence,
        "videos": videos,
        "figures": [f.to_json() for f in figs],
        "beyond_the_paper": beyond_summary,
        "implementations": implementations,
    }


def build_report(store: ResultStore, grid: SweepGrid, out_dir, summaries=(), videos=None,
                 rerun_overlays: bool = True, engine_scan: EngineScan = EngineScan(), engine_impl: str = "c") -> Path:
    """Write index.html, summary.json and the figures into out_dir; returns index.html's path.

    engine_impl: the engine implementation the report's engine side shows (``c`` or ``mjwarp``), named in its
        labels; the implementation comparison appears whenever the store holds both.

    rerun_overlays: rerun the overlay trials on the analytic solver for full-resolution paths
        (otherwise, and always for the engine, the stored decimated paths are drawn).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    d = collect(store, grid, rerun_overlays, engine_scan, engine_impl)
    figs = draw_figures(d, out)
    snap_figs = snap_figures(d, out)
    threshold_fig = figures.threshold_figure(d.curves, out, "threshold_curves", f"{d.label}; jam_rule=snap")
    conv_fig = None
    if d.convergence:
        figures.convergence_figure(d.convergence, out / "convergence.png")
        conv_fig = "convergence.png"
    # the beyond-the-paper studies are run by their own commands and saved next to the store
    beyond_html, beyond_summary, beyond_figs = beyond_sections(store.path, out)
    # the grasp study's section (problem.md section 8), on the grasp grid that goes with this report's grid
    grasp_html, grasp_summary, grasp_figs = grasp_section(store, grasp_grid_for(grid), out, extra=theory_section)
    beyond_html, beyond_summary, beyond_figs = (beyond_html + grasp_html, beyond_summary | {"grasp": grasp_summary},
                                                beyond_figs + grasp_figs)
    # the disagreement atlas, where the store holds its experiment trials (compliant-grasp atlas runs them)
    atlas = stored_atlas(store, d.push.get("analytic"), d.push.get("engine"))
    if atlas is not None:
        beyond_html = atlas_html(atlas) + beyond_html
        d = replace(d, explanation=d.explanation + idealisation_sentence(atlas))
    # MuJoCo Warp against the C engine, when the store holds both implementations' rows
    impl_html, impl_summary = implementations_section(store, grid)
    beyond_html = impl_html + beyond_html
    generated = datetime.now(timezone.utc).isoformat(timespec="seconds")
    all_figs = figs + snap_figs + ([threshold_fig] if threshold_fig else []) + beyond_figs
    summary = summary_json(d, store, all_figs, summaries, videos, beyond_summary, generated, impl_summary)
    if atlas is not None:
        summary["atlas"] = atlas
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1, default=str))
    page = render_page(d, figs, threshold_fig, conv_fig, beyond_html, summaries, videos, store.version, store.path,
                       store.size_bytes(), generated, snap_figs)
    if write_problem_page(out):
        page = link_citations(page)
    index = out / "index.html"
    write_text_atomic(index, page)
    return index
