"""Figures of the beyond-the-paper studies, drawn from their saved JSON (PNG and SVG).

Same conventions as :mod:`.figures`: viridis maps (monotone in lightness),
Okabe-Ito colours with distinct markers and line styles, axes in degrees,
every figure captioned with what was run and the reading used.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figures import FigureFile, _mask_invalid, _plt, _save

OKABE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9", "#F0E442", "#000000")
STYLES = ("-", "--", ":")
MARKERS = ("o", "s", "^", "D", "v")


def _grid_axes(rows, cols):
    plt = _plt()
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.3 * len(cols) + 1, 3.0 * len(rows)), squeeze=False,
                             sharex=True, sharey=True)
    return plt, fig, axes


def _contours(ax, angles, values, levels, step):
    arr = np.array([[np.nan if v is None else v for v in row] for row in values], dtype=float)
    p1, p2 = np.meshgrid(angles, angles, indexing="ij")
    masked = np.ma.masked_invalid(arr)
    mappable = None
    if masked.count() >= 4 and np.nanmax(arr) > np.nanmin(arr):
        mappable = ax.contourf(p1, p2, masked, levels=levels, cmap="viridis", extend="max")
        ax.contour(p1, p2, masked, levels=levels, colors="k", linewidths=0.4)
    _mask_invalid(ax, step)
    ax.set_xlim(0, 90)
    ax.set_ylim(0, 90)
    return mappable


def optimum_figure(study: dict, folder: Path, name: str) -> FigureFile:
    """Per panel: grid (xc)max contours, the 90 % sweet-spot line, grid/refined/continuous optima and the paper's design."""
    panels = study["panels"]
    radii = sorted({p["r"] for p in panels})
    ks = sorted({p["k_ratio"] for p in panels})
    plt, fig, axes = _grid_axes(radii, ks)
    step = study["settings"]["grid_step_deg"]
    n = int(round(90 / step)) + 1
    angles = np.arange(n) * step
    levels = np.arange(0.0, 1.05, 0.05)
    mappable = None
    for p in panels:
        ax = axes[radii.index(p["r"])][ks.index(p["k_ratio"])]
        values = [[None] * n for _ in range(n)]
        for p1, p2, v in p["grid_values"]:
            values[int(round(p1 / step))][int(round(p2 / step))] = v
        m = _contours(ax, angles, values, levels, step)
        mappable = m or mappable
        if p["found"]:
            arr = np.array([[np.nan if v is None else v for v in row] for row in values], dtype=float)
            if np.isfinite(arr).sum() >= 4:
                g1, g2 = np.meshgrid(angles, angles, indexing="ij")
                ax.contour(g1, g2, np.ma.masked_invalid(arr), levels=[p["sweet"]["threshold"]], colors="#D55E00",
                           linewidths=1.4, linestyles="--")
            for d in p["grid_best"]["designs"]:
                ax.plot(*d, "^", color="w", mec="k", ms=5, mew=0.6)
            c = p["continuous"]
            ax.plot(c["phi1_deg"], c["phi2_deg"], "*", color="#F0E442", mec="k", ms=11, mew=0.8)
            title = f"r/l={p['r']:g}, k1/k2={p['k_ratio']:g}: {c['xc_max_fine']:.3f} at ({c['phi1_deg']:.1f}, {c['phi2_deg']:.1f})"
        else:
            title = f"r/l={p['r']:g}, k1/k2={p['k_ratio']:g}: no success"
        ax.plot(25, 45, "o", color="#CC79A7", mec="k", ms=6, mew=0.6)
        ax.set_title(title, fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("phi1 [deg]")
    for row in axes:
        row[0].set_ylabel("phi2 [deg]")
    if mappable is not None:
        fig.colorbar(mappable, ax=axes, shrink=0.8, label="(xc)max / l on the grid (scan step 0.01)")
    margin = study["settings"].get("margin_deg", 0.0)
    within = f", phi1 and phi2 >= {margin:g} deg" if margin else ""
    fig.suptitle(f"Continuous optimum (analytic; closure={study['closure']}, link1_policy={study['link1_policy']}, "
                 f"fingers={study['fingers']}{within})", fontsize=10)
    caption = (f"Continuous optimum per panel (analytic, closure={study['closure']}, fingers={study['fingers']}, "
               f"mu={study['mu']:g}{within}): contours of (xc)max on the {step:g} deg grid, the dashed line is the sweet spot "
               "(90 % of the grid maximum), triangles the grid maxima, the star the continuous optimum (2.5 and 1 deg "
               "refinement, then Nelder-Mead on (xc)max bisected to 1e-4 l), the circle the paper's phi1=25, phi2=45.")
    return _save(fig, folder, name, caption)


def friction_figure(study: dict, folder: Path, name: str) -> FigureFile:
    """Panel maxima of (xc)max against mu, and the share of designs whose (xc)max stays within 0.02 of mu = 2's."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    mus = [float(m) for m in study["mus"]]
    panels = {float(m): v for m, v in study["panels"].items()}
    radii = sorted({p["r"] for p in next(iter(panels.values()))})
    ks = sorted({p["k_ratio"] for p in next(iter(panels.values()))})
    for i, r in enumerate(radii):
        for j, k in enumerate(ks):
            ys = [next(p["max"] for p in panels[m] if p["r"] == r and p["k_ratio"] == k) for m in mus]
            a.plot(mus, ys, STYLES[j % 3], marker=MARKERS[i % 5], color=OKABE[i], label=f"r/l={r:g}, k1/k2={k:g}")
        changes = {float(m): v for m, v in study["changes"].items()}
        b.plot(mus, [changes[m]["by_radius"][str(r)]["share_within"] for m in mus], "-", marker=MARKERS[i % 5],
               color=OKABE[i], label=f"r/l={r:g}")
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xticks(mus)
        ax.set_xticklabels([f"{m:g}" for m in mus])
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.set_xlabel("friction coefficient mu")
        ax.grid(alpha=0.3)
    a.set_ylabel("panel maximum of (xc)max / l")
    a.legend(fontsize=6, ncol=1)
    b.set_ylabel(f"share of designs within {study['agree_within']:g} l of mu={study['reference_mu']:g}")
    b.set_ylim(-0.02, 1.02)
    b.legend(fontsize=7)
    fig.suptitle(f"Friction study (analytic; closure={study['reading']}, fingers={study['fingers']})", fontsize=10)
    caption = (f"Friction study (analytic, closure={study['reading']}, fingers={study['fingers']}; {study['grid']}): "
               f"left, each panel's maximum (xc)max against mu; right, the share of designs whose (xc)max is within "
               f"{study['agree_within']:g} l of its value at mu={study['reference_mu']:g}, per object radius.")
    return _save(fig, folder, name, caption)


def width_figure(study: dict, folder: Path, name: str) -> FigureFile:
    """(xc)max / reach over (phi1, phi2) per panel, with the optimum under both normalisations."""
    panels = study["panels"]
    radii = sorted({p["link"]["r"] for p in panels})
    ks = sorted({p["link"]["k_ratio"] for p in panels})
    plt, fig, axes = _grid_axes(radii, ks)
    values = [v for p in panels for row in p["width"]["values"] for v in row if v is not None]
    # a few narrow graspers (reach -> 0) reach values many times the rest: the scale stops at the 95th percentile
    top = float(np.percentile(values, 95)) if values else 1.0
    levels = np.linspace(0.0, max(top, 0.1), 21)
    mappable = None
    for p in panels:
        w, link = p["width"], p["link"]
        ax = axes[radii.index(link["r"])][ks.index(link["k_ratio"])]
        step = w["angles"][1] - w["angles"][0]
        m = _contours(ax, np.array(w["angles"]), w["values"], levels, step)
        mappable = m or mappable
        for d in w["at"]:
            ax.plot(*d, "*", color="#F0E442", mec="k", ms=10, mew=0.8)
        for d in link["at"]:
            ax.plot(*d, "^", color="w", mec="k", ms=5, mew=0.6)
        ax.set_title(f"r/l={link['r']:g}, k1/k2={link['k_ratio']:g}: max {w['max']:.2f}", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("phi1 [deg]")
    for row in axes:
        row[0].set_ylabel("phi2 [deg]")
    if mappable is not None:
        fig.colorbar(mappable, ax=axes, shrink=0.8, label="(xc)max / reach = 2 (xc)max / rest width (capped)")
    fig.suptitle(f"Workspace per unit rest width (analytic; closure={study['reading']})", fontsize=10)
    caption = (f"Workspace normalised by the grasper's rest width W = 2 reach (analytic, closure={study['reading']}, "
               f"fingers={study['fingers']}, mu={study['mu']:g}; {study['grid']}): (xc)max / reach. Stars mark each "
               "panel's optimum under this measure, triangles the optimum of (xc)max / l; the colour scale stops at the "
               "95th percentile (narrow graspers exceed it); designs with reach < "
               f"{study['min_reach']:g} l (no width) are left out.")
    return _save(fig, folder, name, caption)


def sensitivity_figure(study: dict, folder: Path, name: str) -> FigureFile:
    """Outcome agreement and worst (xc)max error against substeps per trial, the Pareto front and the pick."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    rs = [r for r in study["results"] if r["agreement"] is not None and r["steps_per_trial"]]
    front = [r for r in rs if r["name"] in study["pareto"]]
    best = max((r["agreement"] for r in rs), default=1.0)
    near = [r for r in rs if r["agreement"] >= best - 0.1]  # the right panel zooms on these
    pts = sorted((r["steps_per_trial"], r["agreement"]) for r in front)
    for ax, shown, labelled in ((a, rs, lambda r: r in front), (b, near, lambda r: True)):
        for i, r in enumerate(sorted(shown, key=lambda r: (r["steps_per_trial"], r["agreement"]))):
            pick = r["name"] == study["recommended"]
            ax.plot(r["steps_per_trial"], r["agreement"], "*" if pick else "o", ms=13 if pick else 6,
                    color="#D55E00" if pick else ("#0072B2" if r in front else "#999999"), mec="k", mew=0.5)
            if pick or labelled(r):
                ax.annotate(r["name"], (r["steps_per_trial"], r["agreement"]), fontsize=6,
                            xytext=(4, -8 + 6 * (i % 4)), textcoords="offset points")
        if pts:
            ax.plot(*zip(*pts), "-", color="#0072B2", lw=1, label="Pareto front (agreement vs cost)")
        ax.set_xscale("log")
        ax.set_xlabel("cost: simulation substeps per trial")
        ax.set_ylabel("outcome agreement with the analytic solver")
        ax.grid(alpha=0.3)
    a.legend(fontsize=7)
    if near:
        b.set_ylim(best - 0.1, best + 0.01)
        b.set_xlim(0.8 * min(r["steps_per_trial"] for r in near), 1.25 * max(r["steps_per_trial"] for r in near))
        b.set_title(f"zoom: agreement within 0.1 of the best ({best:.3f})", fontsize=8)
    fig.suptitle(f"Engine-setting sensitivity ({study['subset']}, {study['design']}; closure={study['closure']})",
                 fontsize=10)
    caption = (f"Engine-setting sensitivity on the validation subset '{study['subset']}' ({study['design']} design, "
               f"closure={study['closure']}, fingers={study['fingers']}): outcome agreement against substeps per trial "
               "(right: zoom on the settings within 0.1 of the best); blue points lie on the Pareto front, the star "
               "is the recommended setting, grey points are dominated; the table gives every measure.")
    return _save(fig, folder, name, caption)
