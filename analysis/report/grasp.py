"""The report's grasp section (problem.md section 8): grasps that hold, from the store's grasp table.

:func:`collect_grasp` reads the grasp tests of one grid (the options most rows
share), builds the held workspace under each criterion and stopping rule
(:mod:`evaluation.held`), evaluates the paper's claims on each, and counts the
tests by how their push ended; :func:`grasp_section` draws Figures 4 and 5 for
each, and returns the HTML and the numbers for ``summary.json``. Nothing is
simulated here.
"""

from __future__ import annotations

import html
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from compliant_grasp.analysis.evaluation import PAPER_XC_MAX, evaluate
from compliant_grasp.analysis.evaluation.held import (
    STOP_RULES, STORED_RULES, HeldScans, criteria, held_maxima, load_held_scans,
)
from compliant_grasp.analysis.runs.grasp_runner import rule_versions
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspRow, GraspTable
from compliant_grasp.models import QUICK_GRID, SweepGrid, grid_label

from . import figures

# the grasp study's grid beside each report grid: the full report's is the paper's grid at a 15-deg phi step (the
# full grid's grasp study adds hours; ``compliant-grasp grasp`` runs it); the quick report's is one scan of the
# quick grid (phi1 = phi2 = 45 deg, k1/k2 0.1, r/l 0.9, xc step 0.1), labelled as such, so --quick stays quick
VALIDATE_GRASP_GRID = SweepGrid(phi_step_deg=15.0)
QUICK_GRASP_GRID = SweepGrid(phi_step_deg=45.0, k_ratios=(0.1,), radii=(0.9,), xc_step=0.1)
QUICK_GRASP_CELLS = ((45.0, 45.0, 0.1, 0.9),)


def grasp_grid_for(grid: SweepGrid) -> SweepGrid:
    """The grasp grid that goes with a report grid (the quick one's subset, else the 15-deg grid)."""
    return QUICK_GRASP_GRID if grid == QUICK_GRID else VALIDATE_GRASP_GRID


def grasp_cells_for(grid: SweepGrid):
    """The cells of the grasp grid that validate runs for a report grid (None: every cell)."""
    return QUICK_GRASP_CELLS if grid == QUICK_GRID else None


STOP_TEXT = {"two_point": "stop at two-point contact (the paper's: only captures are grasped)",
             "push_end": "stop where the push ends (capture, deflection limit or jam)",
             "deflection_limit": "push on past a capture to the deflection limit (or a jam or release)"}


@dataclass
class GraspData:
    """What the grasp section shows; rows: the grid's grasp tests (of the dominant options)."""

    grid: SweepGrid
    rows: list[GraspRow]
    scans: dict[str, HeldScans]
    workspaces: dict[tuple[str, str], object] = field(default_factory=dict)  # (stop rule, criterion) -> HeldWorkspace
    claims: dict[tuple[str, str], list] = field(default_factory=dict)
    counts: dict[str, Counter] = field(default_factory=dict)
    options: str = ""

    @property
    def tested(self) -> list[GraspRow]:
        return [g for g in self.rows if g.tested and g.ok]


def collect_grasp(store: ResultStore, grid: SweepGrid, levels=None, version: str | dict | None = None) -> GraspData:
    """The grid's grasp tests (each stored rule's rows of its version: a dict by rule, one version for every
    rule, or by default the code's, :func:`runs.grasp_runner.rule_versions`; the grasp options most rows
    share), their held workspaces under every criterion and stopping rule, and the claims."""
    table = GraspTable(store)
    versions = version if isinstance(version, dict) else (
        {rule: version for rule in STORED_RULES} if version else rule_versions())
    rows = [g for rule in STORED_RULES if rule in versions
            for g in table.rows(stop_rule=rule, version=versions[rule]) if g.scenario.mu == grid.mu]
    dominant = Counter(g.grasp_options for g in rows).most_common(1)
    rows = [g for g in rows if g.grasp_options == dominant[0][0]] if dominant else rows
    d = GraspData(grid, rows, {rule: load_held_scans(rows, grid, rule) for rule in STOP_RULES})
    held = criteria() if levels is None else criteria(levels)
    for rule, scans in d.scans.items():
        if not scans.scans:
            continue
        d.counts[rule] = Counter((g.push_outcome.value if g.push_outcome else "error",
                                  (g.judged(rule)[0] or "not tested") if g.ok else "error") for g in scans.tests)
        for c in held:
            ws = scans.workspace(c)
            d.workspaces[rule, c.name] = ws
            d.claims[rule, c.name] = evaluate(ws)
    return d


def _e(text) -> str:
    return html.escape(str(text))


def _f(v, digits=2) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{digits}f}"


def _table(headers, rows) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def maxima_rows(d: GraspData) -> list[list]:
    """One row per (stopping rule, criterion): the nine panels' maxima, then the named designs at r/l 0.9."""
    out = []
    for (rule, name), ws in d.workspaces.items():
        m = held_maxima(ws)
        panels = [_f(v) + (f" <small>at {', '.join(f'({a:g}, {b:g})' for a, b in ds[:2])}</small>" if ds else "")
                  for (k, r), (v, ds) in m.maxima.items()]
        named = [_f(m.named.get((p1, p2, k))) for (p1, p2) in PAPER_XC_MAX for k in d.grid.k_ratios
                 if k == 0.1]
        holds = sum(c.verdict is True for c in d.claims[rule, name])
        out.append([_e(STOP_TEXT[rule]), _e(name), *panels, *named, f"{holds} / 9"])
    return out


def section_json(d: GraspData, figs: list) -> dict:
    return {
        "grid": grid_label(d.grid), "tests": len(d.rows), "grasp_tested": len(d.tested),
        "counts": {rule: {f"{o} / {v}": n for (o, v), n in sorted(c.items())} for rule, c in d.counts.items()},
        "held": [held_maxima(ws).to_json() | {"claims": {c.id: c.verdict_text for c in d.claims[key]}}
                 for key, ws in d.workspaces.items()],
        "paper_xc_max": {f"{p1:g}/{p2:g}": v for (p1, p2), v in PAPER_XC_MAX.items()},
        "cost": cost_json(d.rows),
        "engine_errors": error_counts(d.rows),
        "figures": [f.to_json() for f in figs],
    }


def own_tests(g: GraspRow) -> list[dict]:
    """A row's finger grasp tests that were simulated for it (a push-on row reuses its push_end row's others)."""
    reused = set(g.record.get("reused", ()))
    return [t for t in g.record.get("tests", ()) if t["finger"] not in reused]


def error_counts(rows: list[GraspRow]) -> dict[str, int]:
    """Engine errors of the finger grasp tests by message, each simulated test once (an error is never a verdict:
    it holds under no criterion)."""
    counts = Counter(t["message"] for g in rows for t in own_tests(g) if t["status"] == "error")
    return dict(counts.most_common())


def cost_json(rows: list[GraspRow]) -> dict:
    """The simulated finger grasp tests (a reused one is counted where it was simulated), per stop rule too."""
    tested = [g for g in rows if g.tested and own_tests(g)]
    wall = sum(g.wall_s for g in tested)
    per_rule = {}
    for rule in sorted({g.stop_rule for g in tested}):
        mine = [g for g in tested if g.stop_rule == rule]
        n, w = sum(len(own_tests(g)) for g in mine), sum(g.wall_s for g in mine)
        per_rule[rule] = {"grasp_tests": n, "engine_wall_s": w, "s_per_test": w / n if n else None}
    return {"grasp_tests": sum(len(own_tests(g)) for g in tested), "trials_tested": len(tested),
            "engine_wall_s": wall, "s_per_tested_trial": wall / len(tested) if tested else None,
            "per_rule": per_rule}


def draw(d: GraspData, out: Path) -> list:
    """Figures 4 and 5 under every criterion and stopping rule."""
    figs = []
    what = f"{grid_label(d.grid)}; engine grasp tests (problem.md section 8)"
    for (rule, name), ws in d.workspaces.items():
        slug = f"{rule}_{name.replace('>=', 'ge').replace('.', 'p')}"
        figs.append(figures.figure4(ws, out, f"grasp_figure4_{slug}", f"{what}; {STOP_TEXT[rule]}"))
        f5 = figures.figure5(ws, out, f"grasp_figure5_{slug}", f"{what}; {STOP_TEXT[rule]}")
        if f5 is not None:
            figs.append(f5)
    return figs


def grasp_html(d: GraspData, figs: list, extra_html: str = "") -> str:
    """The section's HTML: what was tested, the held Figure 4 maxima against the paper, the claims, the cost."""
    parts = ["<h2 id='grasp'>Grasps that hold (problem.md section 8)</h2>"]
    if not d.rows:
        return parts[0] + ("<p>Not run yet: <code>compliant-grasp grasp --store STORE</code> closes both fingers at "
                           "the end of every touching engine push and holds the object.</p>")
    parts.append(f"<p>{_e(grid_label(d.grid))}. {len(d.rows):,} pushes visited by the held scans, {len(d.tested):,} "
                 "of them grasp-tested (the object touched a finger: capture, deflection limit or jam). A held "
                 "workspace takes the outermost xc whose grasp holds under the criterion, scanned from outside in; "
                 "the outcome just outside counts a capture that does not hold as incomplete_closure.</p>")
    for rule, counts in d.counts.items():
        rows = [[_e(o), _e(v), n] for (o, v), n in sorted(counts.items())]
        parts.append(f"<p>Grasp tests by how the push ended, {_e(STOP_TEXT[rule])}:</p>"
                     + _table(["push outcome", "rigid verdict", "trials"], rows))
    heads = [f"max r/l={r:g} k1/k2={k:g}" for r in d.grid.radii for k in d.grid.k_ratios]
    named = [f"({p1:g}, {p2:g}) at k1/k2 0.1 (paper {v:.2f})" for (p1, p2), v in PAPER_XC_MAX.items()]
    parts.append("<p>Held Figure 4: each panel's largest held (xc)max [l] (0: nothing holds), and the paper's named "
                 "designs at r/l = 0.9; paper: 25/45 about 0.45, 10/25 and 25/40 about 0.40.</p>")
    parts.append(_table(["stopping rule", "criterion", *heads, *named, "paper's claims holding"], maxima_rows(d)))
    claim_ids = [c.id for c in next(iter(d.claims.values()), [])]
    rows = [[_e(STOP_TEXT[rule]), _e(name), *(_e(c.verdict_text) for c in cs)] for (rule, name), cs in d.claims.items()]
    parts.append("<p>The claims of problem.md section 6 on each held workspace:</p>"
                 + _table(["stopping rule", "criterion", *claim_ids], rows))
    cost = cost_json(d.rows)
    rules = "; ".join(f"{rule}: {c['grasp_tests']:,} tests, {_f(c['s_per_test'], 2)} s each"
                      for rule, c in cost["per_rule"].items())
    parts.append(f"<p>Cost: {cost['grasp_tests']:,} finger grasp tests simulated in {cost['trials_tested']:,} trials, "
                 f"{cost['engine_wall_s']:.0f} s of engine wall time attributed to them "
                 f"({_f(cost['s_per_tested_trial'], 3)} s per tested trial; {_e(rules)}; a push-on row without a "
                 "capture reuses its push_end tests).</p>")
    errors = error_counts(d.rows)
    if errors:
        parts.append("<p>Engine errors of the finger grasp tests (an error holds under no criterion):</p>"
                     + _table(["message", "tests"], [[_e(m), n] for m, n in errors.items()]))
    parts.append(extra_html)
    for f in figs:
        parts.append(f'<figure><img src="{_e(f.png)}" alt="{_e(f.name)}"><figcaption>{_e(f.caption)}</figcaption>'
                     "</figure>")
    return "".join(parts)


def grasp_section(store: ResultStore, grid: SweepGrid, out_dir, extra=None,
                  version: str | None = None) -> tuple[str, dict, list]:
    """(HTML, summary dict, figures) of the grasp section for one grid; figures are written into out_dir.

    extra: a function GraspData -> (HTML, dict) for the theory comparisons (added to the section and its JSON).
    """
    d = collect_grasp(store, grid, version=version)
    figs = draw(d, Path(out_dir)) if d.workspaces else []
    extra_html, extra_json = extra(d) if extra is not None and d.rows else ("", {})
    return grasp_html(d, figs, extra_html), section_json(d, figs) | extra_json, figs
