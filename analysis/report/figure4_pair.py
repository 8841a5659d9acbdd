"""The report's Figure 4 with both backends side by side, and the difference map on a one-step scale.

Figure 4 (PNG and SVG): rows r/l, and for each k1/k2 two panels, analytic then engine, on one colour scale.
The contours are drawn over the designs that are not degenerate (phi1, phi2 > 0): on the edges phi1 = 0 and
phi2 = 0 (problem.md section 2.5) the workspace jumps between neighbouring designs, and contours there pile
into black bands; the edge designs are drawn as squares in the same colours instead. The paper's named
designs are marked on the r/l = 0.9 panels with the paper's value beside each, and the grid is named inside
the image, so that a copied figure keeps it.

The difference map bins the engine-minus-analytic (xc)max in whole xc steps (0, 1, 2 to 4, 5 to 10, more),
so that a one-step gap has its own colour; zero is white, a design compared on one side only is dark grey,
and the invalid half is hatched.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np

from compliant_grasp.analysis.evaluation import NAMED_DESIGNS, PAPER_XC_MAX, Workspace
from compliant_grasp.models import grid_label

from .figures import CONTOUR_STEP, FigureFile, _plt, _save

NAMED_R = 0.9  # the r/l at which the paper names its designs and values
MARKERS = {(25.0, 45.0): "*", (10.0, 25.0): "o", (25.0, 40.0): "s"}
STEP_BINS = (0.5, 1.5, 4.5, 10.5)  # |difference| bin edges in xc steps: 0 | 1 | 2-4 | 5-10 | more


def _grid_note(fig, grid) -> None:
    fig.text(0.01, 0.005, "\n".join(textwrap.wrap(grid_label(grid), 120)), fontsize=8, va="bottom", ha="left",
             color="#333333", fontweight="bold")


def _invalid(ax, step, edge):
    """The invalid half (phi1 + phi2 > 90 deg), hatched so that no map colour can be mistaken for it."""
    b = 90 + edge
    ax.fill([0, 0, 90 + step, 90 + step, b], [b, 90 + step, 90 + step, 0, 0], facecolor="#EEEEEE",
            edgecolor="#999999", hatch="///", zorder=3, lw=0)
    ax.plot([0, 90], [90, 0], color="#555555", lw=0.8, zorder=4)


def _invalid_cells(ax, step):
    """The invalid designs of a map of cells, each cell hatched (a staircase, exactly the invalid cells)."""
    from matplotlib.patches import Rectangle

    angles = np.arange(0.0, 90.0 + 1e-9, step)
    for p1 in angles:
        for p2 in angles[angles + p1 > 90 + 1e-9]:
            ax.add_patch(Rectangle((p1 - step / 2, p2 - step / 2), step, step, facecolor="#EEEEEE",
                                   edgecolor="#999999", hatch="///", lw=0, zorder=3))


NAME_OFFSETS = {(25.0, 45.0): (5, 5), (25.0, 40.0): (6, -10), (10.0, 25.0): (-6, -12)}  # label offsets [pt]


def _named(ax, grid, r) -> None:
    """The paper's named designs on its r/l, with the paper's value beside each (on the grid or not)."""
    if r != NAMED_R:
        return
    for design in NAMED_DESIGNS:
        ax.plot(*design, MARKERS[design], ms=7, mfc="none", mec="#D55E00", mew=1.4, zorder=6)
        ax.annotate(f"{design[0]:g}/{design[1]:g}: {PAPER_XC_MAX[design]:.2f}", design, xytext=NAME_OFFSETS[design],
                    textcoords="offset points", fontsize=6, color="#D55E00", zorder=6,
                    bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7})


def _panel(ax, ws: Workspace, k, r, levels, norm, cmap):
    values, angles = ws.panel_array(k, r)
    p1, p2 = np.meshgrid(angles, angles, indexing="ij")
    inner = np.ma.masked_invalid(np.where((p1 > 0) & (p2 > 0), values, np.nan))
    if inner.count() >= 4:
        ax.contourf(p1, p2, inner, levels=levels, cmap=cmap, norm=norm)
        lines = ax.contour(p1, p2, inner, levels=levels, colors="k", linewidths=0.35)
        ax.clabel(lines, lines.levels[::4], fontsize=6, fmt="%.1f", inline=True, inline_spacing=2)
    edge = ((p1 == 0) | (p2 == 0)) & np.isfinite(values)
    ax.scatter(p1[edge], p2[edge], c=values[edge], cmap=cmap, norm=norm, marker="s", s=14, edgecolors="k",
               linewidths=0.3, zorder=5, clip_on=False)
    best, where = ws.maximum(k, r)
    if where:
        ax.plot(*zip(*where), "w^", ms=4, mec="k", mew=0.5, zorder=6)
    _invalid(ax, ws.grid.phi_step_deg, 0.0)
    _named(ax, ws.grid, r)
    ax.set_xlim(0, 90)
    ax.set_ylim(0, 90)
    ax.set_title(f"r/l {r:g}, k1/k2 {k:g}\n{ws.backend}: max {best:.2f}", fontsize=7)


def figure4_pair(a: Workspace, b: Workspace, folder: Path, name: str, what_ran: str) -> FigureFile:
    """Figure 4 of both backends: rows r/l, for each k1/k2 the two backends' panels side by side."""
    import matplotlib.colors as mcolors

    plt = _plt()
    grid = a.grid
    rows, cols = grid.radii, grid.k_ratios
    top = max((np.nanmax(ws.panel_array(k, r)[0]) for ws in (a, b) for k in cols for r in rows
               if np.isfinite(ws.panel_array(k, r)[0]).any()), default=1.0)
    levels = np.arange(0.0, max(top, CONTOUR_STEP) + CONTOUR_STEP, CONTOUR_STEP)
    norm, cmap = mcolors.Normalize(0.0, levels[-1]), plt.get_cmap("viridis")
    fig, axes = plt.subplots(len(rows), 2 * len(cols), figsize=(2.6 * 2 * len(cols) + 1.2, 2.6 * len(rows) + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    for i, r in enumerate(rows):
        for j, k in enumerate(cols):
            for side, ws in enumerate((a, b)):
                ax = axes[i][2 * j + side]
                _panel(ax, ws, k, r, levels, norm, cmap)
                if i == len(rows) - 1:
                    ax.set_xlabel("phi1 [deg]")
                if j == 0 and side == 0:
                    ax.set_ylabel("phi2 [deg]")
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, shrink=0.8, label="(xc)max / l (0 = no success)")
    fig.suptitle(f"Figure 4, {a.backend} | {b.backend} side by side ({a.reading.name}, {a.policy.value}, "
                 f"{a.fingers.value})", fontsize=10)
    _grid_note(fig, grid)
    caption = (f"Figure 4: (xc)max/l over (phi1, phi2), rows r/l, for each k1/k2 the {a.backend} panel then the "
               f"{b.backend} panel, one colour scale; contours every {CONTOUR_STEP:g} l over the designs that are not "
               f"degenerate, the degenerate edges (phi1 = 0 or phi2 = 0) as squares; triangles mark each panel's "
               f"maximum; orange marks at r/l {NAMED_R:g}: the paper's named designs with the paper's value "
               f"(25/45 in its optimum region of about 0.45; 10/25 and 25/40 limited near 0.40). Reading: "
               f"{a.label()}. Ran: {what_ran}.")
    return _save(fig, folder, name, caption)


def step_bins(step: float) -> np.ndarray:
    """The difference map's bin edges [l]: whole xc steps either side of zero, open at both ends."""
    inner = [e * step for e in STEP_BINS]
    return np.array([-math.inf, *[-e for e in reversed(inner)], *inner, math.inf])


def difference_steps(a: Workspace, b: Workspace, folder: Path, name: str, what_ran: str) -> FigureFile:
    """(xc)max of b minus a per design, binned in whole xc steps (0 white, one step its own colour)."""
    import matplotlib.colors as mcolors

    plt = _plt()
    grid = a.grid
    rows, cols, step, xs = grid.radii, grid.k_ratios, grid.phi_step_deg, grid.xc_step
    edges = step_bins(xs)
    colours = ["#5E3C99", "#8C6BB1", "#B2ABD2", "#D8DAEB", "#FFFFFF", "#FEE0B6", "#FDB863", "#E08214", "#B35806"]
    cmap = mcolors.ListedColormap(colours).with_extremes(bad=(0, 0, 0, 0))
    finite_edges = np.concatenate(([edges[1] - 10 * xs], edges[1:-1], [edges[-2] + 10 * xs]))
    norm = mcolors.BoundaryNorm(finite_edges, cmap.N)
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.3 * len(cols) + 1.6, 3.0 * len(rows) + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    for i, r in enumerate(rows):
        for j, k in enumerate(cols):
            ax = axes[i][j]
            va, vb = a.panel_array(k, r)[0], b.panel_array(k, r)[0]
            d = np.clip(vb - va, finite_edges[0] + xs / 2, finite_edges[-1] - xs / 2)
            extent = (-step / 2, 90 + step / 2, -step / 2, 90 + step / 2)
            ax.imshow(d.T, origin="lower", extent=extent, cmap=cmap, norm=norm, interpolation="nearest")
            one_side = np.where(np.isnan(va) != np.isnan(vb), 1.0, np.nan)  # compared on one backend only
            ax.imshow(one_side.T, origin="lower", extent=extent, cmap=mcolors.ListedColormap(["#444444"]),
                      interpolation="nearest")
            ok = np.isfinite(vb - va)
            equal = int(np.sum(np.abs((vb - va)[ok]) < edges[5])) if ok.any() else 0
            _invalid_cells(ax, step)
            ax.set_xlim(-step / 2, 90 + step / 2)
            ax.set_ylim(-step / 2, 90 + step / 2)
            ax.set_title(f"r/l {r:g}, k1/k2 {k:g}: {equal} of {int(ok.sum())} equal", fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel("phi1 [deg]")
            if j == 0:
                ax.set_ylabel("phi2 [deg]")
    bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, shrink=0.85,
                       ticks=(finite_edges[:-1] + finite_edges[1:]) / 2)
    steps = ["< -10", "-10..-5", "-4..-2", "-1", "0", "+1", "+2..+4", "+5..+10", "> +10"]
    bar.ax.set_yticklabels([f"{s} steps" for s in steps], fontsize=7)
    bar.set_label(f"(xc)max {b.backend} - {a.backend}, in xc steps of {xs:g} l")
    fig.suptitle(f"(xc)max difference, {b.backend} - {a.backend} ({a.reading.name}), in xc steps", fontsize=10)
    _grid_note(fig, grid)
    caption = (f"Difference map: (xc)max of {b.backend} minus {a.backend} per design (no success counted as 0), in "
               f"whole xc steps of {xs:g} l: white equal, one step either way its own colour (orange: {b.backend} "
               f"larger, purple: smaller), dark grey compared on one side only, hatched invalid designs; panel "
               f"titles count the equal designs. Reading: closure={a.reading.name}, link1_policy={a.policy.value}, "
               f"fingers={a.fingers.value}. Ran: {what_ran}.")
    return _save(fig, folder, name, caption)
