"""The report's figures (matplotlib, PNG and SVG): Figures 4, 5 and 6 of the paper, the
backend difference map, path overlays and the reading-study threshold curves.

Every function draws from already computed data (workspaces, trial results),
writes ``<name>.png`` and ``<name>.svg`` into a folder and returns a
:class:`FigureFile` with the caption that says what was run. Colour maps are
viridis / cividis (monotone in lightness, so they read in grey and for
colour-blind readers); the categorical outcome map uses the Okabe-Ito palette
with a distinct hatch per outcome. Axes are in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from compliant_grasp.models import FingerDesign, right_finger_points
from compliant_grasp.models.atomic_file import atomic_path

from compliant_grasp.analysis.evaluation import PAPER_XC_MAX, Workspace

CONTOUR_STEP = 0.05

# Okabe-Ito colours and one hatch per outcome: distinguishable in colour, in grey and for colour-blind readers.
OUTCOME_STYLE = {
    "success": ("#FFFFFF", ""),
    "incomplete_closure": ("#E69F00", "//"),
    "deflection_limit": ("#0072B2", ".."),
    "released": ("#009E73", "xx"),
    "jammed": ("#CC79A7", "\\\\"),
    "no_contact": ("#999999", ""),
    "error": ("#000000", "++"),
}


@dataclass(frozen=True)
class FigureFile:
    """A written figure: its name, its PNG and SVG file names (relative to the folder) and caption."""

    name: str
    png: str
    svg: str
    caption: str

    def to_json(self) -> dict:
        return {"name": self.name, "png": self.png, "svg": self.svg, "caption": self.caption}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, folder: Path, name: str, caption: str) -> FigureFile:
    folder.mkdir(parents=True, exist_ok=True)
    for ext, kw in ((".png", {"dpi": 110}), (".svg", {})):
        with atomic_path(folder / f"{name}{ext}") as tmp:  # the temporary name keeps the format's suffix
            fig.savefig(tmp, bbox_inches="tight", **kw)
    _plt().close(fig)
    return FigureFile(name, f"{name}.png", f"{name}.svg", caption)


def _mask_invalid(ax, step, edge=0.0):
    """Grey out phi1 + phi2 > 90 deg + edge (invalid designs), the upper right half of each panel.

    edge: 0 for contour maps (the data end on the line), the cell size for maps of cells centred on the grid.
    """
    b = 90 + edge
    ax.fill([0, 0, 90 + step, 90 + step, b], [b, 90 + step, 90 + step, 0, 0], color="#DDDDDD", zorder=3, lw=0)
    ax.plot([0, 90], [90, 0], color="#555555", lw=0.8, zorder=4)
    ax.text(62, 62, "invalid\nphi1+phi2>90", ha="center", va="center", fontsize=7, color="#555555", zorder=4)


def figure4(ws: Workspace, folder: Path, name: str, what_ran: str, vmax: float | None = None) -> FigureFile:
    """(xc)max/l over (phi1, phi2): rows r/l, columns k1/k2, contours every 0.05.

    vmax: top of the colour scale [l] (give both backends the same one to compare them); default: the data's.
    """
    plt = _plt()
    grid = ws.grid
    rows, cols = grid.radii, grid.k_ratios
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.3 * len(cols) + 1, 3.0 * len(rows)), squeeze=False,
                             sharex=True, sharey=True)
    top = vmax if vmax is not None else max((np.nanmax(ws.panel_array(k, r)[0]) for k in cols for r in rows
                                             if np.isfinite(ws.panel_array(k, r)[0]).any()), default=1.0)
    levels = np.arange(0.0, max(top, CONTOUR_STEP) + CONTOUR_STEP, CONTOUR_STEP)
    mappable = None
    for i, r in enumerate(rows):
        for j, k in enumerate(cols):
            ax = axes[i][j]
            values, angles = ws.panel_array(k, r)
            p1, p2 = np.meshgrid(angles, angles, indexing="ij")
            masked = np.ma.masked_invalid(values)
            if masked.count() >= 4:
                mappable = ax.contourf(p1, p2, masked, levels=levels, cmap="viridis", extend="neither")
                lines = ax.contour(p1, p2, masked, levels=levels, colors="k", linewidths=0.4)
                # labels on every fourth level (0.2 l apart) and only where a line is long enough to carry one:
                # near phi2 = 0 the levels crowd into a narrow band and every label there would overlap
                ax.clabel(lines, lines.levels[::4], fontsize=6, fmt="%.1f", inline=True, inline_spacing=2,
                          use_clabeltext=True)
            best, where = ws.maximum(k, r)
            if where:
                ax.plot(*zip(*where), "w^", ms=4, mec="k", mew=0.5)
            _mask_invalid(ax, grid.phi_step_deg)
            ax.set_xlim(0, 90)
            ax.set_ylim(0, 90)
            ax.set_title(f"r/l={r:g}, k1/k2={k:g}: max {best:.2f}", fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel("phi1 [deg]")
            if j == 0:
                ax.set_ylabel("phi2 [deg]")
    if mappable is not None:
        fig.colorbar(mappable, ax=axes, shrink=0.8, label="(xc)max / l (0 = no success)")
    caption = (f"Figure 4 ({ws.backend}): (xc)max/l over (phi1, phi2), rows r/l, columns k1/k2, contours every "
               f"0.05, invalid half (phi1+phi2 > 90 deg) greyed, triangles mark each panel's maximum. "
               f"Reading: {ws.label()}. Ran: {what_ran}.")
    fig.suptitle(f"Figure 4 - {ws.backend} ({ws.reading.name}, {ws.policy.value}, {ws.fingers.value})", fontsize=10)
    return _save(fig, folder, name, caption)


def difference_map(a: Workspace, b: Workspace, folder: Path, name: str, what_ran: str) -> FigureFile:
    """(xc)max of b minus a over (phi1, phi2) per panel (cividis: dark = b smaller, light = b larger)."""
    plt = _plt()
    grid = a.grid
    rows, cols = grid.radii, grid.k_ratios
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.3 * len(cols) + 1, 3.0 * len(rows)), squeeze=False,
                             sharex=True, sharey=True)
    diffs = {(k, r): b.panel_array(k, r)[0] - a.panel_array(k, r)[0] for k in cols for r in rows}
    finite = [np.nanmax(np.abs(d)) for d in diffs.values() if np.isfinite(d).any()]
    lim = max(max(finite, default=0.0), 0.01)
    image = None
    step = grid.phi_step_deg
    for i, r in enumerate(rows):
        for j, k in enumerate(cols):
            ax = axes[i][j]
            d = diffs[(k, r)]
            image = ax.imshow(d.T, origin="lower", extent=(-step / 2, 90 + step / 2, -step / 2, 90 + step / 2),
                              cmap="cividis", vmin=-lim, vmax=lim, interpolation="nearest")
            ok = np.isfinite(d)
            share = float(np.mean(np.abs(d[ok]) <= 0.02 + 1e-6)) if ok.any() else math.nan
            _mask_invalid(ax, step, step)
            ax.set_xlim(-step / 2, 90 + step / 2)
            ax.set_ylim(-step / 2, 90 + step / 2)
            ax.set_title(f"r/l={r:g}, k1/k2={k:g}: {100 * share:.0f}% within 0.02", fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel("phi1 [deg]")
            if j == 0:
                ax.set_ylabel("phi2 [deg]")
    fig.colorbar(image, ax=axes, shrink=0.8, label=f"(xc)max {b.backend} - {a.backend} [l]")
    fig.suptitle(f"(xc)max difference, {b.backend} - {a.backend} ({a.reading.name})", fontsize=10)
    caption = (f"Difference map: (xc)max of {b.backend} minus {a.backend} per design (no success counted as 0), "
               f"cividis (dark: {b.backend} smaller, light: larger); panel titles give the share within 0.02. "
               f"Reading: closure={a.reading.name}, link1_policy={a.policy.value}, fingers={a.fingers.value}. "
               f"Ran: {what_ran}.")
    return _save(fig, folder, name, caption)


def figure5(ws: Workspace, folder: Path, name: str, what_ran: str, r: float = 0.9) -> FigureFile | None:
    """The outcome just outside each design's workspace at r/l = 0.9, one panel per k1/k2."""
    if r not in ws.grid.radii:
        return None
    plt = _plt()
    from matplotlib.patches import Patch, Rectangle

    cols = ws.grid.k_ratios
    step = ws.grid.phi_step_deg
    fig, axes = plt.subplots(1, len(cols), figsize=(3.6 * len(cols), 3.8), squeeze=False, sharey=True)
    for j, k in enumerate(cols):
        ax = axes[0][j]
        for (p1, p2), w in ws.panel(k, r).items():
            if not w.complete:
                continue
            label = "error" if w.outcome_beyond is None else w.outcome_beyond.value
            colour, hatch = OUTCOME_STYLE[label]
            ax.add_patch(Rectangle((p1 - step / 2, p2 - step / 2), step, step, facecolor=colour, hatch=hatch,
                                   edgecolor="#333333", lw=0.2))
        _mask_invalid(ax, step, step)
        ax.set_xlim(-step / 2, 90 + step / 2)
        ax.set_ylim(-step / 2, 90 + step / 2)
        ax.set_aspect("equal")
        ax.set_title(f"r/l={r:g}, k1/k2={k:g}", fontsize=9)
        ax.set_xlabel("phi1 [deg]")
        if j == 0:
            ax.set_ylabel("phi2 [deg]")
    handles = [Patch(facecolor=c, hatch=h, edgecolor="#333333", label=o) for o, (c, h) in OUTCOME_STYLE.items()
               if o != "success"]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
    fig.suptitle(f"Figure 5 - {ws.backend}: outcome just outside the workspace ({ws.reading.name})", fontsize=10)
    fig.subplots_adjust(bottom=0.22)
    caption = (f"Figure 5 ({ws.backend}): failure outcome of the first grid xc just outside each design's workspace, "
               f"r/l = {r:g}, one panel per k1/k2 (no_contact: every solved xc succeeds, or nothing succeeds and the "
               f"object at xc = 0 never touches). Reading: {ws.label()}. Ran: {what_ran}.")
    return _save(fig, folder, name, caption)


def path_overlays(cases: list[dict], folder: Path, name: str, what_ran: str) -> FigureFile:
    """th1(y), th2(y) [deg] of the deciding finger, analytic (thin solid) against engine (thick dashed, with a
    marker at each stored path point, drawn on top), one panel per case that has a path.

    cases: dicts with 'title' and, per backend name, a FingerResult (or None) under 'analytic' and 'engine'.
    """
    plt = _plt()
    drawn = [c for c in cases if any(c.get(b) is not None and len(c[b].path) for b in ("analytic", "engine"))]
    n = len(drawn)
    ncol = max(1, min(3, n))
    nrow = max(1, math.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.3 * nrow), squeeze=False)
    styles = {"analytic": dict(ls="-", lw=1.0, zorder=2, alpha=0.9),
              "engine": dict(ls="--", lw=2.0, zorder=3, marker="o", ms=3.5, mfc="white", dashes=(4, 2))}
    colours = {"th1": "#0072B2", "th2": "#D55E00"}
    backends_drawn = set()
    for ax, case in zip(axes.flat, drawn):
        for backend, style in styles.items():
            f = case.get(backend)
            if f is None or len(f.path) == 0:
                continue
            backends_drawn.add(backend)
            for q in ("th1", "th2"):
                ax.plot(f.path.y, np.degrees(getattr(f.path, q)), color=colours[q], **style,
                        label=f"{q} {backend} ({case.get(backend + '_outcome', '?')})")
        ax.set_title(case["title"], fontsize=7)
        ax.set_xlabel("travel y since first contact [l]")
        ax.set_ylabel("deflection [deg]")
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.tight_layout()
    which = {"analytic": "analytic solver thin solid", "engine": "engine thick dashed with a marker per stored point"}
    shown = ", ".join(which[b] for b in ("analytic", "engine") if b in backends_drawn) or "no paths stored"
    panels = "one trial" if n == 1 else f"{n} trials"
    caption = ("Path overlays: joint deflections th1 (blue) and th2 (orange) of the deciding finger against travel "
               f"since its first contact ({shown}), for {panels} representative of the paper's named designs "
               "(each the grid design nearest to the named one, as its panel title says); outcomes in the legends. "
               f"Ran: {what_ran}.")
    return _save(fig, folder, name, caption)


def figure6(design: FingerDesign, r: float, xc: float, end_angles: tuple[float, float] | None, folder: Path,
            name: str, what_ran: str, travel: float | None = None, first_yc: float | None = None,
            named: FingerDesign | None = None) -> FigureFile:
    """A design drawn at rest (both fingers) and, when given, the right finger at the end of its push.

    named: the design the figure stands for when ``design`` is the grid's nearest to it (said in the caption).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    for sign, label in ((1, "rest pose"), (-1, None)):
        joint2, tip = right_finger_points(design)
        xs = [0, sign * joint2[0], sign * tip[0]]
        ys = [0, joint2[1], tip[1]]
        ax.plot(xs, ys, "-o", color="#0072B2", lw=3, ms=5, label=label)
    if end_angles is not None and first_yc is not None and travel is not None:
        joint2, tip = right_finger_points(design, *end_angles)
        ax.plot([0, joint2[0], tip[0]], [0, joint2[1], tip[1]], "-o", color="#D55E00", lw=2, ms=4,
                label="right finger at two-point contact (analytic)")
        centre_y = first_yc - travel
        ax.add_patch(plt.Circle((xc, centre_y), r, fill=False, color="#D55E00", ls="--", lw=1.2))
        ax.add_patch(plt.Circle((xc, first_yc), r, fill=False, color="#555555", lw=1.0, label="object at first contact"))
    ax.axhline(0, color="k", lw=2)
    ax.text(-2.0, -0.15, "robot face (y = 0)", fontsize=7)
    ax.annotate(f"phi1 = {design.phi1_deg:g} deg", (0.35, 0.08), fontsize=8)
    ax.annotate(f"phi2 = {design.phi2_deg:g} deg", right_finger_points(design)[0] + np.array([0.05, -0.1]), fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(-2.2, 2.2)
    ax.set_ylim(-0.3, 3.2)
    ax.set_xlabel("x [l]")
    ax.set_ylabel("y [l]")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"Figure 6: phi1={design.phi1_deg:g}, phi2={design.phi2_deg:g} deg, k1/k2={design.k_ratio:g}",
                 fontsize=9)
    pushed = end_angles is not None and first_yc is not None and travel is not None
    if named is not None and named != design:
        which = (f"the grid design nearest to the paper's near-optimum ({named.phi1_deg:g}, {named.phi2_deg:g}) deg, "
                 f"k1/k2 = {named.k_ratio:g}: phi1 = {design.phi1_deg:g}, phi2 = {design.phi2_deg:g} deg, "
                 f"k1/k2 = {design.k_ratio:g},")
    else:
        which = (f"the paper's near-optimum design (phi1 = {design.phi1_deg:g}, phi2 = {design.phi2_deg:g} deg, "
                 f"k1/k2 = {design.k_ratio:g})")
    end = (f", and the right finger at the end of its analytic push against the object r/l = {r:g} at its "
           f"(xc)max, xc/l = {xc:g} (object at first contact solid, at the end dashed)" if pushed else
           f", rest pose only (the store has no analytic success for it at r/l = {r:g})")
    caption = f"Figure 6: {which} at rest, both fingers{end}. Ran: {what_ran}."
    return _save(fig, folder, name, caption)


def threshold_figure(curves: list, folder: Path, name: str, what_ran: str) -> FigureFile | None:
    """(xc)max of the named designs against beta_min, one panel per k1/k2, the paper's values dashed."""
    if not curves:
        return None
    plt = _plt()

    ks = sorted({c.k_ratio for c in curves})
    fig, axes = plt.subplots(1, len(ks), figsize=(4.2 * len(ks), 3.6), squeeze=False, sharey=True)
    colours = {(25.0, 45.0): "#0072B2", (10.0, 25.0): "#D55E00", (25.0, 40.0): "#009E73"}
    markers = {"analytic": "o-", "engine": "s--"}
    for ax, k in zip(axes[0], ks):
        for c in (c for c in curves if c.k_ratio == k):
            colour = colours.get(c.design, "#555555")
            ax.plot(c.thresholds_deg, c.xc_max, markers.get(c.backend, "-"), color=colour, ms=3, lw=1,
                    label=f"({c.design[0]:g}, {c.design[1]:g}) {c.backend}")
        for d, v in PAPER_XC_MAX.items():
            ax.axhline(v, color=colours[d], ls=":", lw=1)
        ax.set_title(f"r/l = 0.9, k1/k2 = {k:g}", fontsize=9)
        ax.set_xlabel("beta_min [deg] (90 = equator)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("(xc)max / l")
    axes[0][0].legend(fontsize=6)
    caption = ("Threshold curves: (xc)max of the paper's named designs (phi1, phi2) = (25, 45), (10, 25), (25, 40) "
               "at r/l = 0.9 against the closure reading beta_min (0 to 90 deg in 5 deg steps; two-point contact "
               "with max(beta) > beta_min and min(beta) < 90 deg), per backend (analytic circles, engine squares), "
               "link1_policy=push, fingers=independent; dotted lines: the paper's values (about 0.45 for (25, 45), "
               f"0.40 for the two Figure 5 examples). Ran: {what_ran}.")
    return _save(fig, folder, name, caption)


def convergence_figure(result: dict, path) -> None:
    """The engine's convergence study (``sim.convergence.study``): th1, th2 at the end of each trial against each halving level."""
    plt = _plt()

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (key, seq) in zip(axes, result["levels"].items()):
        names = [lv["name"] for lv in seq]
        for k, trial in enumerate(result["trials"]):
            label = "{}/{}/{} r={} xc={}".format(*trial)
            ax.plot(names, [lv["rows"][k][1] for lv in seq], "o-", label=f"th1 {label}")
            ax.plot(names, [lv["rows"][k][2] for lv in seq], "x--")
        ax.set_title(f"halving {key}")
        ax.set_ylabel("deflection at the end [deg]")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
