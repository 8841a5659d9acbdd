"""The report's stratified verdict, snap and jam sections: their figures and HTML, from :class:`.collect.ReportData`.

Figures (PNG and SVG, as in :mod:`.figures`): the agreement per stratum, the
map of the analytic trials whose outcome a snap decides (their outcome differs
between jam_rule=snap and stop) over (phi1, phi2) per panel, and the path of
one snap in both backends (th1, th2 [deg] against travel [l]).
"""

from __future__ import annotations

import math

import numpy as np

from compliant_grasp.analysis.evaluation import SNAP_CONFIG_TOL, SNAP_TRAVEL_TOL
from compliant_grasp.models import SweepGrid

from .collect import ReportData
from .figures import FigureFile, _mask_invalid, _plt, _save
from .sections import esc, figure_html, fmt, table


def _pct(v: float) -> str:
    return "n/a" if v is None or math.isnan(v) else f"{100 * v:.1f} %"


def strata_figure(d: ReportData, folder, name: str = "strata") -> FigureFile | None:
    """Outcome agreement and (xc)max agreement within 0.02 [%] per stratum, bar labels giving the counts."""
    st = d.strata
    if st is None:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    x = np.arange(len(st.strata))
    for off, (what, colour, hatch) in zip((-0.2, 0.2), (("outcomes", "#0072B2", ""),
                                                      ("(xc)max within 0.02", "#E69F00", "//"))):
        vals, notes = [], []
        for s in st.strata:
            v, n = (s.outcome_agreement, s.matched) if what == "outcomes" else (s.share_002, s.designs)
            vals.append(0.0 if math.isnan(v) else 100 * v)
            notes.append(f"n={n}")
        bars = ax.bar(x + off, vals, 0.38, color=colour, hatch=hatch, edgecolor="k", lw=0.5, label=what)
        for b, note in zip(bars, notes):
            ax.text(b.get_x() + b.get_width() / 2, b.get_height() + 1, note, ha="center", fontsize=7)
    ax.set_xticks(x, [s.name.replace("_", "-") for s in st.strata])
    ax.set_ylim(0, 112)
    ax.set_ylabel("agreement [%]")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)  # beside the bars, over none
    ax.set_title(f"Engine against analytic per stratum (analytic jam_rule={st.jam_rule})", fontsize=9)
    caption = (f"Stratified agreement: share of matched trials whose outcomes agree (blue) and of designs whose "
               f"(xc)max agrees within 0.02 (orange, hatched) per stratum: quasi-static (no snap in either "
               f"backend's deciding push, design not degenerate), snap (a snap in either), degenerate (phi1 = 0 "
               f"or phi2 = 0); n: matched trials and compared designs. Reading: closure={st.reading}, "
               f"link1_policy=push, fingers={st.fingers}, analytic jam_rule={st.jam_rule}, engine swept once "
               f"(default rule). Ran: {d.label}.")
    return _save(fig, folder, name, caption)


def decided_map(d: ReportData, folder, name: str = "snap_decided_map") -> FigureFile | None:
    """Analytic trials whose outcome a snap decides, counted per design over (phi1, phi2), one panel per (r, k)."""
    dec = d.snaps.decided if d.snaps is not None else None
    if dec is None:
        return None
    plt = _plt()
    grid: SweepGrid = d.grid
    rows, cols, step = grid.radii, grid.k_ratios, grid.phi_step_deg
    angles = np.arange(0.0, 90.0 + 1e-9, step)
    top = max(dec.per_cell.values(), default=1)
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.3 * len(cols) + 1, 3.0 * len(rows)), squeeze=False,
                             sharex=True, sharey=True)
    image = None
    for i, r in enumerate(rows):
        for j, k in enumerate(cols):
            ax = axes[i][j]
            counts = np.full((len(angles), len(angles)), np.nan)
            for design in (g for g in grid.designs() if g.k_ratio == k):
                cell = (design.phi1_deg, design.phi2_deg, k, r)
                counts[int(round(cell[0] / step)), int(round(cell[1] / step))] = dec.per_cell.get(cell, 0)
            image = ax.imshow(counts.T, origin="lower", extent=(-step / 2, 90 + step / 2, -step / 2, 90 + step / 2),
                              cmap="viridis", vmin=0, vmax=max(top, 1), interpolation="nearest")
            _mask_invalid(ax, step, step)
            ax.set_xlim(-step / 2, 90 + step / 2)
            ax.set_ylim(-step / 2, 90 + step / 2)
            n = sum(v for c, v in dec.per_cell.items() if c[2] == k and c[3] == r)
            ax.set_title(f"r/l={r:g}, k1/k2={k:g}: {n} trials", fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel("phi1 [deg]")
            if j == 0:
                ax.set_ylabel("phi2 [deg]")
    fig.colorbar(image, ax=axes, shrink=0.8, label="trials whose outcome a snap decides")
    fig.suptitle("Where a snap decides the outcome (analytic, jam_rule=snap against stop)", fontsize=10)
    caption = (f"Where a snap decides: per design, the analytic trials whose outcome under jam_rule=snap differs "
               f"from that under jam_rule=stop ({dec.decided:,} of {dec.compared:,} trials stored under both rules), "
               f"rows r/l, columns k1/k2, invalid half greyed. Reading: closure={d.reading.name}, "
               f"link1_policy=push, fingers={d.fingers.value}. Ran: {d.label}.")
    return _save(fig, folder, name, caption)


def snap_overlay(d: ReportData, folder, name: str = "snap_overlay") -> FigureFile | None:
    """th1, th2 [deg] against travel [l] of one snapped push in each backend (and the analytic push under stop);
    circles mark where equilibrium was lost, crosses where the finger came to rest."""
    ov = d.snaps.overlay if d.snaps is not None else None
    if not ov:
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 3.4), squeeze=False)
    styles = {"analytic, jam_rule=snap": "-", "engine, jam_rule=snap": "--", "analytic, jam_rule=stop": ":"}
    for ax, q in zip(axes[0], ("th1", "th2")):
        for label, ls in styles.items():
            f = ov.get(label)
            if f is None or len(f.path) == 0:
                continue
            line, = ax.plot(f.path.y, np.degrees(getattr(f.path, q)), ls, lw=1.3,
                            label=f"{label.replace(', jam_rule=snap', '')} ({f.ending.value}, {len(f.snaps)} snaps)"
                            if "snap" in label else f"{label} ({f.ending.value})")
            for e in f.snaps:
                ax.plot([e.travel], [math.degrees(getattr(e, f"{q}_before"))], "o", color=line.get_color(), ms=5,
                        mfc="none")
                ax.plot([e.rest_travel], [math.degrees(getattr(e, f"{q}_after"))], "x", color=line.get_color(), ms=5)
        ax.set_xlabel("travel y since first contact [l]")
        ax.set_ylabel(f"{q} [deg]")
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=6)
    fig.suptitle(f"A snap in both backends: {ov['title']}", fontsize=9)
    caption = (f"One snap in both backends ({ov['title']}): th1 (left) and th2 (right) against travel since first "
               "contact, analytic under jam_rule=snap solid, engine dashed, analytic under jam_rule=stop dotted; "
               "circles where equilibrium was lost, crosses where the finger came to rest (the engine's once "
               f"settled; paths as stored, decimated). Ran: {d.label}.")
    return _save(fig, folder, name, caption)


def snap_figures(d: ReportData, folder) -> list[FigureFile]:
    """The stratum, snap map and snap overlay figures that the data allow."""
    return [f for f in (strata_figure(d, folder), decided_map(d, folder), snap_overlay(d, folder)) if f is not None]


def _fig(figs, name) -> str:
    return figure_html(next((f for f in figs if f.name == name), None))


def strata_html(d: ReportData, figs) -> str:
    """The stratified verdict: outcome and (xc)max agreement per stratum."""
    st = d.strata
    if st is None:
        return ""
    rows = [[f"<b>{esc(s.name.replace('_', '-'))}</b><br><small>{esc(s.description)}</small>", s.matched,
             _pct(s.outcome_agreement), s.designs, _pct(s.share_001), _pct(s.share_002)] for s in st.strata]
    return ("<h2 id='strata'>Where the engine reproduces the mechanics: the verdict per stratum</h2>"
            f"<p>Matched trials split by what decides them (closure={esc(st.reading)}, link1_policy=push, "
            f"fingers={esc(st.fingers)}, analytic jam_rule={esc(st.jam_rule)}; the engine is swept once, under the "
            "default rule). A design's (xc)max is placed by the trials that set it (at its (xc)max and just "
            "outside, on either backend).</p>"
            + table(["stratum", "matched trials", "outcomes agree", "designs compared", "(xc)max within 0.01",
                     "(xc)max within 0.02"], rows) + _fig(figs, "strata"))


def snaps_html(d: ReportData, figs) -> str:
    """The snap section: counts per backend, where a snap decides, what the snaps became, matched pushes."""
    sn = d.snaps
    if sn is None:
        return ""
    parts = ["<h2 id='snaps'>Snaps (problem.md section 2, item 4)</h2>",
             "<p>A push snaps where its equilibrium branch ends: under jam_rule=snap the analytic finger jumps to "
             "where it comes to rest; the engine's finger moves by its dynamics under either rule, and its snaps "
             "are detected from its joint rates and closed once the finger has settled (problem.md section 7.6). "
             "A push is one finger of one trial that touched the object (link1_policy=push). The engine scans "
             "stop at their first success.</p>"]
    parts.append(table(
        ["backend", "jam_rule", "pushes", "snapped pushes", "snap events", "landed in (events)",
         "snapped pushes ended (outcome)"],
        [[esc(c.backend), esc(c.jam_rule), c.pushes, c.snapped, c.events,
          esc(", ".join(f"{k} {v}" for k, v in c.landed.items()) or "none"),
          esc(", ".join(f"{k} {v}" for k, v in c.ended.items()) or "none")] for c in sn.counts]))
    if sn.decided is not None:
        dec = sn.decided
        parts.append(f"<p>Where a snap decides: {dec.decided:,} of {dec.compared:,} analytic trials stored under both "
                     f"jam rules change outcome between jam_rule=stop and snap (closure={esc(d.reading.name)}, "
                     f"fingers={esc(d.fingers.value)}).</p>")
        if dec.changes:
            parts.append(table(["outcome under stop", "outcome under snap", "trials"],
                               [[esc(a), esc(b), n] for (a, b), n in sorted(dec.changes.items(),
                                                                            key=lambda kv: -kv[1])]))
        parts.append(_fig(figs, "snap_decided_map"))
    else:
        parts.append("<p>The store holds no analytic push sweep under jam_rule=stop: where a snap decides is not "
                     "shown.</p>")
    m = sn.matches
    if m is not None:
        parts.append(_matches_html(m))
    parts.append(_fig(figs, "snap_overlay"))
    return "\n".join(parts)


def _matches_html(m) -> str:
    """Pushes snapping in both backends, matched under the settled rule and the travel rule."""
    tol = math.degrees(SNAP_CONFIG_TOL)
    loss, rest = m.gap_percentiles("before"), m.gap_percentiles("after")
    rules = [["settled (problem.md section 7.6)",
              f"a snap of each lands at one contact site (tip, link 2, link 1, free, two-point) with settled "
              f"configurations within {fmt(tol, 1)} deg in both joints", m.settled,
              _pct(m.settled / m.both if m.both else math.nan)],
             ["travel and label", f"a snap of each within {fmt(SNAP_TRAVEL_TOL, 3)} l of loss travel, "
              "landing in the same contact state", m.matched, _pct(m.matched / m.both if m.both else math.nan)]]
    return (f"<p>Matched pushes (the same trial and finger on both backends, both touching): {m.pushes:,}. Both "
            f"snap in {m.both:,}, only {esc(m.first)} in {m.only_first:,}, only {esc(m.second)} in "
            f"{m.only_second:,}. Of the pushes where both snap:</p>"
            + table(["rule", "two snaps are one where", "pushes matched", "share"], rules)
            + f"<p>The tolerance is the backends' own disagreement on the same pushes where each loses equilibrium "
              f"(the larger joint-angle difference of the first snaps' configurations before the jump): median "
              f"{fmt(loss['median'], 2)} deg, upper quartile {fmt(loss['p75'], 2)} deg, 90th percentile "
              f"{fmt(loss['p90'], 2)} deg over {loss['n']:,} pushes. "
              f"Once settled, the closest pair at one site differs by a median {fmt(rest['median'], 2)} deg (90th "
              f"percentile {fmt(rest['p90'], 2)} deg, {rest['n']:,} pushes with a pair at one site). The travel "
              f"rule asks for identical labels (on the cone's boundary sliding and sticking are one rest) and loss "
              f"travels within its tolerance, while the two losses lie a few hundredths of l apart: {m.near:,} "
              f"pushes have a pair within it whatever the landing.</p>"
            + f"<p>Unseen by the engine: {m.unseen_events:,} analytic snap events in matched pushes jump by less "
              f"than the engine's smallest visible jump (<code>sim.detect.smallest_seen_jump</code>, 0.27 rad at "
              f"the default push); in {m.unseen_pushes:,} of the {m.only_first:,} pushes where only "
              f"{esc(m.first)} snaps, every snap is of that kind. The landed states of each push's first "
              f"snap:</p>"
            + table([f"{m.first} landed", f"{m.second} landed", "pushes"],
                    [[esc(x), esc(y), n] for (x, y), n in sorted(m.landed_pairs.items(), key=lambda kv: -kv[1])]))


def jams_html(d: ReportData) -> str:
    """The pushes that still end jammed, per backend and jam rule, one row per class (message) with its count."""
    sn = d.snaps
    if sn is None:
        return ""
    head = ("<h2 id='jammed'>The remaining jammed pushes</h2><p>Every push (either finger) that ends jammed, grouped "
            "by its message, per backend, link-1 policy and jam rule; the engine's messages come from one table "
            "(<code>sim/endings.py</code>), the analytic solver's from its kernel's codes.</p>")
    if not sn.jams:
        return head + "<p>No push ends jammed.</p>"
    return head + table(["backend", "link1_policy", "jam_rule", "class (message)", "pushes", "on degenerate designs"],
                        [[esc(j.backend), esc(j.policy), esc(j.jam_rule), esc(j.message), j.count, j.degenerate]
                         for j in sn.jams])
