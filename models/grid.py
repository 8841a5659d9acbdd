"""The paper's sweep (problem.md section 5): the design grid and the xc scan, pruned by geometry."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .geometry import rest_reach
from .outcomes import Outcome
from .bounds import BOUNDS
from .params import FingerDesign, _check, _finite, _reals


@dataclass(frozen=True)
class SweepGrid:
    """A design grid: phi1, phi2 on a step with phi1 + phi2 <= 90, stiffness ratios, radii, mu.

    Attributes:
        phi_step_deg: grid step of phi1 and phi2 [deg], dividing 90 (paper: 5).
        k_ratios: values of k1/k2 (paper: 0.1, 1, 10).
        radii: object radii r/l (paper: 0.1, 0.5, 0.9).
        mu: friction coefficient (paper: 2).
        xc_step: step of the xc scan [l] (paper: 0.01).
    """

    phi_step_deg: float = 5.0
    k_ratios: tuple[float, ...] = (0.1, 1.0, 10.0)
    radii: tuple[float, ...] = (0.1, 0.5, 0.9)
    mu: float = 2.0
    xc_step: float = 0.01

    def __post_init__(self):
        o = "SweepGrid"
        s = _finite(o, "phi_step_deg", self.phi_step_deg)
        n = 90.0 / s if s > 0 else math.nan
        _check(o, "phi_step_deg", s, math.isfinite(n) and abs(n - round(n)) < 1e-9 and s <= 90,
               "a step > 0 that divides 90")
        ks = _reals(o, "k_ratios", self.k_ratios, None, "a non-empty tuple of numbers")
        rs = _reals(o, "radii", self.radii, None, "a non-empty tuple of numbers")
        _check(o, "k_ratios", self.k_ratios, bool(ks), BOUNDS["k_ratio"].text("each k_ratio"))
        _check(o, "radii", self.radii, bool(rs), BOUNDS["r"].text("each r"))
        for k in ks:
            BOUNDS["k_ratio"].check(o, "k_ratios", k)
        for r in rs:
            BOUNDS["r"].check(o, "radii", r)
        BOUNDS["mu"].check(o, "mu", _finite(o, "mu", self.mu))
        BOUNDS["xc_step"].check(o, "xc_step", self.xc_step)
        object.__setattr__(self, "k_ratios", ks)
        object.__setattr__(self, "radii", rs)

    def angles(self) -> list[tuple[float, float]]:
        """(phi1, phi2) [deg] with phi1 + phi2 <= 90, phi1-major order (190 pairs at 5 deg)."""
        n = int(round(90.0 / self.phi_step_deg))
        return [(i * self.phi_step_deg, j * self.phi_step_deg) for i in range(n + 1) for j in range(n + 1 - i)]

    def designs(self) -> list[FingerDesign]:
        """Every design of the grid: angles x stiffness ratios."""
        return [FingerDesign(p1, p2, k) for k in self.k_ratios for p1, p2 in self.angles()]


def check_xc_step(step, name: str = "step") -> float:
    """The xc scan step of one design as a float, or ParameterError naming name and the valid range
    (``bounds.BOUNDS['scan_step']``)."""
    return BOUNDS["scan_step"].check("", name, step)


def xc_scan(design: FingerDesign, r: float, step: float = 0.01) -> np.ndarray:
    """The xc values a scan must solve, from outside in (descending), shape (n,).

    The right finger's rest pose spans 0 <= x <= reach; an object whose centre
    lies beyond ``reach + r`` can never touch it, and the left finger (the right
    one at -xc) can only be touched when xc <= r, so values beyond
    ``max(reach, 0) + r`` are pruned by geometry: their outcome is no_contact.
    Values are exact multiples of step, rounded to 1e-9.
    """
    check_xc_step(step)
    r = _finite("xc_scan", "r", r)
    _check("xc_scan", "r", r, r > 0, "r > 0")
    top = int(math.floor((rest_reach(design) + r) / step + 1e-9))
    return np.round(np.arange(top, -1, -1) * step, 9)


@dataclass(frozen=True)
class XcMax:
    """The workspace of one design and object radius (problem.md section 5).

    xc_max: largest grid xc with success [l], or None when no grid value succeeds.
    outcome_beyond: the outcome at the next grid value outside xc_max (at the
        first pruned value, no_contact, when every solved value succeeds; at
        xc = 0 when none does).
    xcs, outcomes: the values solved, from outside in, and their outcomes (None for an engine error).
    """

    xc_max: float | None
    outcome_beyond: Outcome | None
    xcs: tuple[float, ...]
    outcomes: tuple[Outcome | None, ...]


def xc_max_from(xcs, outcomes, step: float = 0.01) -> XcMax:
    """Reduce a scan (descending xcs, stopping at or after the first success) to its XcMax."""
    xcs = tuple(float(x) for x in xcs)
    outcomes = tuple(outcomes)
    for i, (x, o) in enumerate(zip(xcs, outcomes)):
        if o is Outcome.SUCCESS:
            beyond = outcomes[i - 1] if i > 0 else Outcome.NO_CONTACT
            return XcMax(x, beyond, xcs[: i + 1], outcomes[: i + 1])
    return XcMax(None, outcomes[-1] if outcomes else Outcome.NO_CONTACT, xcs, outcomes)


PAPER_GRID = SweepGrid()
QUICK_GRID = SweepGrid(phi_step_deg=15.0, xc_step=0.05)  # validate --quick: a coarse look in about a minute


def grid_label(grid: SweepGrid) -> str:
    """How a grid is named in every output: the paper's grid, the quick grid, or a sub-grid, with its steps."""
    if grid == PAPER_GRID:
        return "the paper's full grid (phi step 5 deg, xc step 0.01)"
    kind = "QUICK coarse grid" if grid == QUICK_GRID else "sub-grid"
    return (f"{kind} (phi step {grid.phi_step_deg:g} deg, xc step {grid.xc_step:g}, "
            f"k1/k2 {', '.join(f'{k:g}' for k in grid.k_ratios)}, r/l {', '.join(f'{r:g}' for r in grid.radii)}, "
            f"mu {grid.mu:g}) - not the paper's grid")
