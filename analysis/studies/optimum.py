"""The continuous design optimum: the (phi1, phi2) that maximises (xc)max per panel, beyond the 5 deg grid.

Per panel (k1/k2, r/l), under one closure reading and fingers option, with the
analytic solver:

1. the grid: (xc)max of every design on the ``grid_step_deg`` grid (the paper's
   5 deg) by the paper's scan (xc from outside in, step 0.01, first success);
2. successive refinement: lattices of ``refine_steps_deg`` (2.5 then 1 deg),
   each covering +-1 previous step around the ``seeds`` best designs so far;
3. continuous: Nelder-Mead (``scipy.optimize.minimize``, derivative free) over
   (phi1, phi2) from the best refined design, on the *fine* (xc)max: the
   scan's (xc)max refined by bisection towards the next grid value outside, to
   ``xc_tol`` [l]. The fine value resolves the workspace edge to 1e-4 l where
   the scan's resolves 0.01; it is the edge of the outermost success found by
   the scan (a success island narrower than one scan step further out is not
   looked for).

The *sweet spot* (the paper's words) is the set of grid designs whose (xc)max
is within 10 % of the panel's grid maximum: its size in designs and deg^2
(designs x step^2), its phi1 and phi2 extents, and the phi1 span along the
optimum's phi2 row (the paper: "phi1 can vary across about 30 deg").

The engine confirms the result: its (xc)max (the same scan, :func:`sim.xc_max`)
at the continuous optimum (rounded to 0.1 deg), the grid optimum and the
paper's phi1 = 25, phi2 = 45.

Angles in degrees (designs are given in degrees), lengths in link lengths.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, FingerDesign, FingersOption, GraspObject, Outcome, ParameterError,
    Scenario,
)

from compliant_grasp import sim
from compliant_grasp.analysis.store import write_text_atomic
from compliant_grasp.analysis.solver import run_trial, xc_max

PAPER_OPTIMUM = (25.0, 45.0)
SWEET_FRACTION = 0.9  # the sweet spot: (xc)max >= 90 % of the panel maximum
XC_STEP = 0.01


@dataclass(frozen=True)
class OptimumSettings:
    """How hard the optimum is looked for.

    grid_step_deg: the first grid's step [deg], dividing 90 (paper: 5); also the sweet spot's resolution.
    refine_steps_deg: the successive lattices' steps [deg], decreasing.
    seeds: designs kept between refinement stages, >= 1.
    xc_tol: bisection tolerance of the fine (xc)max [l], > 0.
    simplex_deg: Nelder-Mead's initial simplex size [deg], > 0.
    xatol_deg: Nelder-Mead's design tolerance [deg], > 0.
    maxfev: Nelder-Mead's largest number of objective evaluations, >= 1.
    margin_deg: the search keeps phi1 and phi2 >= margin_deg [deg], >= 0: away from the
        degenerate edges phi1 = 0 and phi2 = 0 (problem.md section 2, item 5), where tiny
        perturbations change the outcome.
    """

    grid_step_deg: float = 5.0
    refine_steps_deg: tuple[float, ...] = (2.5, 1.0)
    seeds: int = 3
    xc_tol: float = 1e-4
    simplex_deg: float = 1.0
    xatol_deg: float = 0.05
    maxfev: int = 60
    margin_deg: float = 0.0

    def __post_init__(self):
        n = 90.0 / self.grid_step_deg if self.grid_step_deg > 0 else math.nan
        if not (math.isfinite(n) and abs(n - round(n)) < 1e-9):
            raise ParameterError(f"OptimumSettings.grid_step_deg={self.grid_step_deg!r} is out of range; "
                                 "valid: a step > 0 that divides 90")
        steps = tuple(float(s) for s in self.refine_steps_deg)
        if any(s <= 0 for s in steps) or any(b >= a for a, b in zip((self.grid_step_deg,) + steps, steps)):
            raise ParameterError(f"OptimumSettings.refine_steps_deg={self.refine_steps_deg!r} is out of range; "
                                 "valid: steps > 0, each smaller than the one before (grid step first)")
        object.__setattr__(self, "refine_steps_deg", steps)
        for name, ok, valid in (("seeds", self.seeds >= 1, "an integer >= 1"), ("xc_tol", self.xc_tol > 0, "> 0"),
                                ("simplex_deg", self.simplex_deg > 0, "> 0"), ("xatol_deg", self.xatol_deg > 0, "> 0"),
                                ("maxfev", self.maxfev >= 1, "an integer >= 1"),
                                ("margin_deg", 0 <= self.margin_deg < 45, "0 <= margin_deg < 45")):
            if not ok:
                raise ParameterError(f"OptimumSettings.{name}={getattr(self, name)!r} is out of range; valid: {valid}")


def valid_design(phi1: float, phi2: float, margin: float = 0.0) -> bool:
    """Whether (phi1, phi2) [deg] is a valid design (both >= 0, sum <= 90, problem.md section 1), both >= margin [deg]."""
    return phi1 >= margin - 1e-12 and phi2 >= margin - 1e-12 and phi1 + phi2 <= 90.0 + 1e-12


def fine_xc_max(design: FingerDesign, r: float, scenario: Scenario, reading: ClosureReading = TWO_POINT,
                fingers: FingersOption = FingersOption.INDEPENDENT, xc_tol: float = 1e-4,
                step: float = XC_STEP) -> tuple[float, float]:
    """(scan (xc)max, fine (xc)max) [l]: the paper's scan, then bisection towards the next value outside.

    No success on the scan gives (0, 0).
    """
    scan = xc_max(design, r, scenario, reading, fingers, step=step)
    if scan.xc_max is None:
        return 0.0, 0.0
    lo, hi = scan.xc_max, scan.xc_max + step
    while hi - lo > xc_tol:
        mid = 0.5 * (lo + hi)
        trial = run_trial(design, GraspObject(r, mid), scenario, reading, fingers)
        if trial.outcome is Outcome.SUCCESS:
            lo = mid
        else:
            hi = mid
    return scan.xc_max, lo


@dataclass(frozen=True)
class SweetSpot:
    """The grid designs within 10 % of the panel's grid maximum.

    designs: how many; area_deg2: designs x step^2 [deg^2];
    phi1_range, phi2_range: their extents (min, max) [deg];
    phi1_span_at_phi2: the phi1 extent [deg] of the sweet designs on the grid row
        of the sweet spot nearest the optimum's phi2, and that row's phi2 [deg].
    """

    threshold: float
    designs: int
    area_deg2: float
    phi1_range: tuple[float, float]
    phi2_range: tuple[float, float]
    phi1_span_at_phi2: tuple[float, float]


@dataclass(frozen=True)
class PanelOptimum:
    """One panel's optimum, every stage's result and the engine's confirmation (None when not run).

    grid_best: (value [l], designs [(phi1, phi2) deg] reaching it) on the first grid.
    refined: (phi1, phi2, scan (xc)max) after the last refinement lattice.
    continuous: (phi1, phi2, fine (xc)max) from Nelder-Mead.
    paper: (scan, fine) (xc)max of the paper's phi1 = 25, phi2 = 45.
    engine: name -> {phi1, phi2, xc_max, outcome_beyond} for 'continuous', 'grid' and 'paper'.
    evaluations: designs solved; seconds: wall time of the analytic part.
    grid_values: (phi1, phi2, scan (xc)max) of every first-grid design, for the figure.
    """

    k_ratio: float
    r: float
    grid_best: tuple[float, list[tuple[float, float]]]
    refined: tuple[float, float, float]
    continuous: tuple[float, float, float]
    paper: tuple[float, float]
    sweet: SweetSpot
    nelder_mead: dict
    evaluations: int
    seconds: float
    grid_values: tuple[tuple[float, float, float], ...] = ()
    engine: dict | None = None

    @property
    def found(self) -> bool:
        """Whether any design succeeds (otherwise there is no optimum and the angles are NaN)."""
        return self.grid_best[0] > 0.0

    def to_json(self) -> dict:
        d = asdict(self)
        d["found"] = self.found
        d["grid_values"] = [list(v) for v in self.grid_values]
        d["grid_best"] = {"xc_max": self.grid_best[0], "designs": [list(x) for x in self.grid_best[1]]}
        d["refined"] = dict(zip(("phi1_deg", "phi2_deg", "xc_max"), self.refined))
        d["continuous"] = dict(zip(("phi1_deg", "phi2_deg", "xc_max_fine"), self.continuous))
        for stage in ("refined", "continuous"):
            d[stage] = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d[stage].items()}
        d["paper"] = {"phi1_deg": PAPER_OPTIMUM[0], "phi2_deg": PAPER_OPTIMUM[1], "xc_max": self.paper[0],
                      "xc_max_fine": self.paper[1]}
        return d


class _Objective:
    """(xc)max of designs of one panel, memoised: (phi1, phi2) [deg] -> (scan, fine) [l]."""

    def __init__(self, k_ratio, r, scenario, reading, fingers, xc_tol):
        self.k, self.r, self.scenario, self.reading, self.fingers, self.xc_tol = (
            k_ratio, r, scenario, reading, fingers, xc_tol)
        self.memo: dict[tuple[float, float], tuple[float, float]] = {}

    def __call__(self, phi1: float, phi2: float) -> tuple[float, float]:
        key = (round(float(phi1), 9), round(float(phi2), 9))
        if key not in self.memo:
            design = FingerDesign(key[0], key[1], self.k)
            self.memo[key] = fine_xc_max(design, self.r, self.scenario, self.reading, self.fingers, self.xc_tol)
        return self.memo[key]


def _lattice(step: float) -> list[tuple[float, float]]:
    n = int(round(90.0 / step))
    return [(i * step, j * step) for i in range(n + 1) for j in range(n + 1 - i)]


def _around(seeds, step: float, reach: float, margin: float = 0.0) -> list[tuple[float, float]]:
    """Lattice points of step within +-reach [deg] of any seed, valid designs (within the margin) only."""
    m = int(round(reach / step))
    out = set()
    for p1, p2 in seeds:
        i0, j0 = round(p1 / step), round(p2 / step)
        for i in range(i0 - m, i0 + m + 1):
            for j in range(j0 - m, j0 + m + 1):
                d = (round(i * step, 9), round(j * step, 9))
                if valid_design(*d, margin):
                    out.add(d)
    return sorted(out)


def _best(values: dict, n: int) -> list[tuple[float, float]]:
    """The n designs with the largest (scan, fine) values (ties: the smaller phi1, then phi2)."""
    return sorted(values, key=lambda d: (-values[d][0], -values[d][1], d))[:n]


def sweet_spot(grid: dict[tuple[float, float], float], step: float, phi2_opt: float,
               fraction: float = SWEET_FRACTION) -> SweetSpot:
    """The designs of a grid (phi1, phi2) -> (xc)max within fraction of its maximum (see :class:`SweetSpot`)."""
    best = max(grid.values())
    threshold = fraction * best
    sweet = [d for d, v in grid.items() if v >= threshold - 1e-12 and best > 0]
    if not sweet:  # no success anywhere: no sweet spot
        return SweetSpot(threshold, 0, 0.0, (math.nan, math.nan), (math.nan, math.nan), (math.nan, math.nan))
    p1 = [d[0] for d in sweet]
    p2 = [d[1] for d in sweet]
    row = min({d[1] for d in sweet}, key=lambda v: abs(v - phi2_opt))
    on_row = [d[0] for d in sweet if d[1] == row]
    span = max(on_row) - min(on_row) if on_row else 0.0
    return SweetSpot(threshold, len(sweet), len(sweet) * step * step, (min(p1), max(p1)), (min(p2), max(p2)),
                     (span, row))


def panel_optimum(k_ratio: float, r: float, scenario: Scenario | None = None, reading: ClosureReading = TWO_POINT,
                  fingers: FingersOption = FingersOption.INDEPENDENT,
                  settings: OptimumSettings = OptimumSettings()) -> PanelOptimum:
    """One panel's optimum by the three stages of the module docstring (analytic only)."""
    from scipy.optimize import minimize

    scenario = scenario or Scenario()
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    t0 = time.monotonic()
    f = _Objective(k_ratio, r, scenario, reading, fingers, settings.xc_tol)
    step = settings.grid_step_deg
    m = settings.margin_deg
    grid = {d: f(*d) for d in _lattice(step) if valid_design(*d, m)}
    grid_max = max(v[0] for v in grid.values())
    grid_designs = sorted(d for d, v in grid.items() if v[0] >= grid_max - 1e-9)

    sweet = sweet_spot({d: v[0] for d, v in grid.items()}, step, math.nan)
    if grid_max <= 0.0:  # nothing succeeds on the grid: no optimum to refine
        none = (math.nan, math.nan, 0.0)
        return PanelOptimum(k_ratio, r, (0.0, []), none, none, f(*PAPER_OPTIMUM), sweet,
                            {"skipped": "no design of the grid succeeds"}, len(f.memo), time.monotonic() - t0,
                            tuple((d[0], d[1], v[0]) for d, v in grid.items()))
    seeds = _best(grid, settings.seeds)
    previous = step
    for s in settings.refine_steps_deg:
        stage = {d: f(*d) for d in _around(seeds, s, previous, m)}
        seeds = _best(stage | {d: f(*d) for d in seeds}, settings.seeds)
        previous = s
    refined = seeds[0]

    def objective(x):
        p1, p2 = float(x[0]), float(x[1])
        if not valid_design(p1, p2, m):
            return 1.0 + max(0.0, m - p1) + max(0.0, m - p2) + max(0.0, p1 + p2 - 90.0)
        return -f(p1, p2)[1]

    x0 = np.array(refined, dtype=float)
    h = settings.simplex_deg
    simplex = np.array([x0, x0 + [h, 0.0], x0 + [0.0, h]])
    # a simplex leaving the valid triangle is turned inward, so no start point is penalised
    simplex = np.array([p if valid_design(*p, m) else x0 - (p - x0) for p in simplex])
    res = minimize(objective, x0, method="Nelder-Mead",
                   options={"initial_simplex": simplex, "xatol": settings.xatol_deg, "fatol": settings.xc_tol,
                            "maxfev": settings.maxfev})
    cont = (float(res.x[0]), float(res.x[1]))
    best_refined_fine = f(*refined)[1]
    if not valid_design(*cont, m) or -res.fun < best_refined_fine:
        cont = refined  # Nelder-Mead found nothing better than its start
    cont_value = f(*cont)[1]

    sweet = sweet_spot({d: v[0] for d, v in grid.items()}, step, cont[1])
    return PanelOptimum(
        k_ratio, r, (grid_max, grid_designs), (refined[0], refined[1], f(*refined)[0]), (cont[0], cont[1], cont_value),
        f(*PAPER_OPTIMUM), sweet,
        {"nfev": int(res.nfev), "nit": int(res.nit), "success": bool(res.success), "message": str(res.message)},
        len(f.memo), time.monotonic() - t0, tuple((d[0], d[1], v[0]) for d, v in grid.items()))


def engine_confirmation(opt: PanelOptimum, scenario: Scenario, reading: ClosureReading, fingers: FingersOption,
                        engine_options=None) -> dict:
    """The engine's (xc)max (the paper's scan) at the continuous optimum (to 0.1 deg), the grid optimum and the paper's."""
    grid_design = min(opt.grid_best[1], key=lambda d: math.hypot(d[0] - opt.continuous[0], d[1] - opt.continuous[1]))
    cont = (round(opt.continuous[0], 1), round(opt.continuous[1], 1))
    if not valid_design(*cont):
        cont = (opt.continuous[0], 90.0 - opt.continuous[0])
    out = {}
    for name, (p1, p2) in (("continuous", cont), ("grid", grid_design), ("paper", PAPER_OPTIMUM)):
        scan = sim.xc_max(FingerDesign(p1, p2, opt.k_ratio), opt.r, scenario, reading, fingers, options=engine_options)
        analytic = xc_max(FingerDesign(p1, p2, opt.k_ratio), opt.r, scenario, reading, fingers)
        out[name] = {"phi1_deg": p1, "phi2_deg": p2, "xc_max": scan.xc_max,
                     "outcome_beyond": scan.outcome_beyond.value if scan.outcome_beyond else None,
                     "analytic_xc_max": analytic.xc_max, "trials": len(scan.xcs)}
    return out


@dataclass(frozen=True)
class OptimumStudy:
    """Every panel's optimum under one reading."""

    reading: str
    fingers: str
    link1_policy: str
    mu: float
    settings: OptimumSettings
    panels: tuple[PanelOptimum, ...]
    seconds: float
    engine_seconds: float = 0.0
    notes: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        return {"closure": self.reading, "fingers": self.fingers, "link1_policy": self.link1_policy, "mu": self.mu,
                "settings": asdict(self.settings), "seconds": self.seconds, "engine_seconds": self.engine_seconds,
                "panels": [p.to_json() for p in self.panels], "notes": self.notes}


def optimum_study(k_ratios: Sequence[float] = (0.1, 1.0, 10.0), radii: Sequence[float] = (0.1, 0.5, 0.9),
                  scenario: Scenario | None = None, reading: ClosureReading = TWO_POINT,
                  fingers: FingersOption = FingersOption.INDEPENDENT, settings: OptimumSettings = OptimumSettings(),
                  engine: bool = True, engine_options=None, stream=None) -> OptimumStudy:
    """The optimum of every panel (rows r/l, columns k1/k2), confirmed in the engine when ``engine``."""
    stream = stream if stream is not None else sys.stderr
    scenario = scenario or Scenario()
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    t0 = time.monotonic()
    panels, engine_s, notes = [], 0.0, []
    for r in radii:
        for k in k_ratios:
            p = panel_optimum(k, r, scenario, reading, fingers, settings)
            if engine and p.found:
                te = time.monotonic()
                p = PanelOptimum(**{**p.__dict__, "engine": engine_confirmation(p, scenario, reading, fingers,
                                                                                engine_options)})
                engine_s += time.monotonic() - te
            stream.write(f"optimum k1/k2={k:g} r/l={r:g}: grid {p.grid_best[0]:.2f}, continuous "
                         f"({p.continuous[0]:.1f}, {p.continuous[1]:.1f}) -> {p.continuous[2]:.4f}; paper (25, 45) "
                         f"{p.paper[1]:.4f}; {p.evaluations} designs in {p.seconds:.1f} s\n")
            panels.append(p)
    return OptimumStudy(reading.name, fingers.value, scenario.link1_policy.value, scenario.mu, settings,
                        tuple(panels), time.monotonic() - t0, engine_s, notes)


# problem.md's default reading, and beta_min = 60 deg of the reading study's family (the literal equator
# reading gives no analytic success on the paper's grid, so it has no optimum to find).
DEFAULT_READINGS = (TWO_POINT, ClosureReading(60.0))


def write_studies(studies: Sequence[OptimumStudy], path) -> None:
    """Save studies as JSON ({"studies": [...]}) for the report; the folder is created."""
    import json
    from pathlib import Path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps({"studies": [s.to_json() for s in studies]}, indent=1, default=str))
