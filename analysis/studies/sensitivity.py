"""Engine-setting sensitivity: which MuJoCo settings reproduce the quasi-static mechanics, at what cost.

A fixed validation *subset* (:class:`Subset`: designs x stiffness ratios x
radii) is run on the analytic solver once and on the engine under each
*setting* (:class:`Setting`: engine options and push speed) of a grid over the
factors of :data:`FACTORS` (cone, impratio, noslip
iterations, time step, solver tolerance, integrator, push speed, capsule
radius eps, solref time constant). ``design='oat'`` varies one factor at a time
around the baseline (the driver's defaults; 1 + 13 settings); ``'factorial'``
runs every combination (1728 settings: a cluster's job).

Every trial goes through the result store (:func:`.sweep.run_sweep`), keyed on
its engine options and push speed, so a rerun solves only what is missing, and
the baseline setting reuses the main sweep's engine rows. The engine's cost
(substeps and wall time per trial) is booked per setting in the store's file
(table ``sensitivity_cost``) as trials are simulated.

Engine scans follow the paper's (outside in, step ``xc_step``, ending at the
first success under the reading) but, with ``Subset.window``, start ``window``
[l] outside the analytic (xc)max instead of at the finger's reach: the engine's
edge is then found exactly unless it lies beyond the window (its first trial
succeeds: counted as *censored*, error at least the window). ``window=None``
scans from the reach, as the paper does.

Per setting (all under one closure reading and fingers option):

- outcome agreement: the share of the engine's trials whose outcome equals the
  analytic outcome at the same xc;
- (xc)max error: |engine - analytic| per cell (no success counts as 0), median
  and worst;
- tip creep: on ``creep_cases`` trials whose analytic right finger sticks at
  the tip (rerun with full paths), how far the engine's tip moves in the world
  over the analytic sticking interval (a sticking tip does not move) [l], and
  the largest joint-angle gap to the analytic path there [deg];
- joint-limit overshoot: how far ``a1 = phi1 + th1`` went below 0 [deg] at the
  end of every engine push ended by the deflection limit;
- cost: substeps per trial and wall seconds per trial (contaminated by other
  load on the machine, stated as measured).

The recommendation rule (:func:`recommend`): among the settings without engine
errors and with a median tip creep of at most ``CREEP_LIMIT``, those whose
outcome agreement is within two standard errors (at least ``AGREEMENT_SLACK``)
of the best and whose worst (xc)max error is within ``XC_SLACK`` of the best
worst error, the cheapest in substeps per trial.
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, ContactState, FingerDesign, FingersOption, GraspObject,
    Outcome, ParameterError, Scenario, TrialResult, right_finger_points, xc_max_from, xc_scan,
)

from compliant_grasp.analysis.solver import run_trial
from compliant_grasp.analysis.store import ResultStore, options_text
from compliant_grasp.sim.driver import run_trials as engine_batch
from compliant_grasp.analysis.runs import Runner, analytic_runner, run_sweep
from compliant_grasp.analysis.evaluation import load_scans, workspace

from .engine_settings import (
    AGREEMENT_SLACK, CHUNK, CREEP_LIMIT, FACTORS, SMALL, XC_SLACK, CostBook, Setting, Subset, refused_settings, settings,
)


def _engine_runner(setting: Setting, book: CostBook, stop, nthread: int) -> Runner:
    """The engine's batch for one setting, booking substeps and wall time (options as the main sweep stores them)."""
    def run(specs):
        stats, t0, n = {}, time.monotonic(), 0
        try:
            for group in engine_batch(specs, setting.engine, nthread, stats=stats):
                n += len(group)
                yield group
        finally:
            book.add(setting, n, int(stats.get("steps", 0)), time.monotonic() - t0)

    return Runner("engine", setting.engine.as_dict(), run, CHUNK, stop)


def _window(subset: Subset, analytic_max: dict):
    """The xcs function of run_sweep: each cell's scan from window outside its analytic (xc)max."""

    def xcs(design: FingerDesign, r: float):
        full = xc_scan(design, r, subset.xc_step)
        if subset.window is None:
            return list(full)
        top = analytic_max[(design.phi1_deg, design.phi2_deg, design.k_ratio, r)] + subset.window
        return [float(x) for x in full if x <= top + 1e-9]

    return xcs


def _stick_interval(path) -> tuple[float, float] | None:
    """The first tip-sticking interval of a path [l of travel], or None."""
    idx = [i for i, s in enumerate(path.state) if s is ContactState.TIP_STICK]
    if not idx:
        return None
    i0 = idx[0]
    i1 = i0
    while i1 + 1 < len(path) and path.state[i1 + 1] is ContactState.TIP_STICK:
        i1 += 1
    return float(path.y[i0]), float(path.y[min(i1 + 1, len(path) - 1)])


def _tip_world(design: FingerDesign, th1, th2, y) -> np.ndarray:
    """Tip positions in the world frame (the grasper advanced by y) [l], shape (n, 2)."""
    _, tip = right_finger_points(design, np.asarray(th1), np.asarray(th2))
    return tip + np.stack([np.zeros_like(np.asarray(y, dtype=float)), np.asarray(y, dtype=float)], axis=-1)


def creep(analytic: TrialResult, engine: TrialResult) -> dict | None:
    """The engine's right-finger tip creep over the analytic sticking interval (see the module docstring)."""
    a, e = analytic.right.path, engine.right.path
    span = _stick_interval(a)
    if span is None or len(e) < 2:
        return None
    y0, y1 = span
    y1 = min(y1, float(e.y[-1]))
    if y1 <= y0:
        return None
    ys = np.linspace(y0, y1, 41)
    th_e = np.interp(ys, e.y, e.th1), np.interp(ys, e.y, e.th2)
    th_a = np.interp(ys, a.y, a.th1), np.interp(ys, a.y, a.th2)
    w = _tip_world(engine.design, *th_e, ys)
    gap = max(float(np.max(np.abs(th_e[0] - th_a[0]))), float(np.max(np.abs(th_e[1] - th_a[1]))))
    return {"phi1_deg": engine.design.phi1_deg, "phi2_deg": engine.design.phi2_deg, "k_ratio": engine.design.k_ratio,
            "r": engine.obj.r, "xc": engine.obj.xc, "interval": [y0, y1],
            "creep": float(np.linalg.norm(w[-1] - w[0])), "path_gap_deg": math.degrees(gap)}


def _creep_specs(subset: Subset, scenario: Scenario, n: int) -> list[tuple]:
    """Up to n subset trials whose analytic right finger sticks at the tip longest (solved here, cheap)."""
    found = []
    for p1, p2, k, r in subset.cells():
        design = FingerDesign(p1, p2, k)
        for xc in xc_scan(design, r, 0.05):
            t = run_trial(design, GraspObject(r, float(xc)), scenario)
            span = _stick_interval(t.right.path)
            if span is not None and span[1] - span[0] > 0.02:
                found.append((span[1] - span[0], (p1, p2, k, r, float(xc)), t))
    found.sort(key=lambda x: -x[0])
    chosen, seen = [], set()
    for _, (p1, p2, k, r, xc), t in found:  # one case per design, the longest first
        if (p1, p2) not in seen:
            seen.add((p1, p2))
            chosen.append(t)
        if len(chosen) == n:
            break
    return chosen


@dataclass(frozen=True)
class SettingResult:
    """One setting's measurements (see the module docstring); None where nothing was measurable."""

    name: str
    factors: dict
    trials: int
    agreement: float | None
    xc_error_median: float | None
    xc_error_worst: float | None
    censored: int
    errors: int
    creep_median: float | None
    creep_worst: float | None
    path_gap_deg_worst: float | None
    overshoot_deg_median: float | None
    overshoot_deg_worst: float | None
    steps_per_trial: float | None
    wall_s_per_trial: float | None
    cells: list = field(default_factory=list)
    creep_cases: list = field(default_factory=list)
    booked_trials: int = 0  # engine trials simulated for this setting over all runs (the cost's sample)
    booked_wall_s: float = 0.0

    def to_json(self) -> dict:
        return asdict(self)


def _median(v):
    return statistics.median(v) if v else None


def evaluate_setting(store: ResultStore, subset: Subset, setting: Setting, analytic_scans, analytic_ws,
                     reading: ClosureReading, fingers: FingersOption, creep_cases, book: CostBook,
                     nthread: int = 0) -> SettingResult:
    """Measure one setting from the stored trials (its engine sweep must have run)."""
    scenario = setting.scenario()
    text = options_text(setting.engine.as_dict())
    rows = [t for t in store.trials("engine") if t.options == text and t.scenario == scenario
            and t.version == store.version_of("engine")]
    by_cell: dict = {}
    for t in rows:
        by_cell.setdefault((t.design.phi1_deg, t.design.phi2_deg, t.design.k_ratio, t.obj.r), {})[round(t.obj.xc, 9)] = t
    agree = total = censored = errors = 0
    xc_err, overshoot, cells = [], [], []
    xcs_of = _window(subset, {c: (w.xc_max or 0.0) for c, w in analytic_ws.cells.items()})
    for cell in subset.cells():
        stored = by_cell.get(cell, {})
        design = FingerDesign(cell[0], cell[1], cell[2])
        xcs, outcomes = [], []
        for xc in xcs_of(design, cell[3]):
            t = stored.get(round(xc, 9))
            if t is None:
                break
            tr = t.trial()
            o = tr.outcome_under(reading, fingers)[0]
            xcs.append(xc)
            outcomes.append(o)
            if o is None:
                errors += 1
            ta = analytic_scans.trial(cell, xc)
            if ta is not None:
                total += 1
                agree += ta.trial().outcome_under(reading, fingers)[0] is o
            for f in (t.right, t.left):
                if f.ending.value == "deflection_limit" and f.status.value == "ok":
                    overshoot.append(max(0.0, -math.degrees(design.phi1 + f.theta1)))
            if o is Outcome.SUCCESS:
                break
        scan = xc_max_from(xcs, outcomes, subset.xc_step)
        a = analytic_ws.cells[cell]
        cut = subset.window is not None and bool(xcs) and outcomes[0] is Outcome.SUCCESS and xcs[0] < \
            float(xc_scan(design, cell[3], subset.xc_step)[0])
        censored += cut
        err = abs((scan.xc_max or 0.0) - a.value)
        xc_err.append(err)
        cells.append({"cell": list(cell), "analytic": a.xc_max, "engine": scan.xc_max, "error": err,
                      "censored": cut, "engine_beyond": scan.outcome_beyond.value if scan.outcome_beyond else None,
                      "analytic_beyond": a.outcome_beyond.value if a.outcome_beyond else None})
    creeps = []
    if creep_cases:
        specs = [(t.design, t.obj, scenario) for t in creep_cases]
        stats = {}
        engine = {(t.design, t.obj.xc): t for g in engine_batch(specs, setting.engine, nthread, stats=stats) for t in g}
        for ta in creep_cases:
            te = engine.get((ta.design, ta.obj.xc))
            c = creep(ta, te) if te is not None and te.status.value == "ok" else None
            if c is not None:
                creeps.append(c)
    n, steps, wall = book.get(setting)
    cv = [c["creep"] for c in creeps]
    return SettingResult(
        setting.name, setting.factors(), total, agree / total if total else None, _median(xc_err),
        max(xc_err) if xc_err else None, censored, errors, _median(cv), max(cv) if cv else None,
        max((c["path_gap_deg"] for c in creeps), default=None), _median(overshoot), max(overshoot, default=None),
        steps / n if n else None, wall / n if n else None, cells, creeps, n, wall)


def pareto(results: Sequence[SettingResult]) -> list[str]:
    """Names of the settings no other setting beats in both outcome agreement (higher) and substeps per trial (lower)."""
    ok = [r for r in results if r.agreement is not None and r.steps_per_trial is not None]
    front = []
    for r in ok:
        if not any((o.agreement >= r.agreement and o.steps_per_trial < r.steps_per_trial) or
                   (o.agreement > r.agreement and o.steps_per_trial <= r.steps_per_trial) for o in ok):
            front.append(r.name)
    return front


def recommend(results: Sequence[SettingResult]) -> tuple[str | None, str]:
    """The recommended setting by the module docstring's rule, and the rule's numbers in words.

    The agreement slack is the larger of AGREEMENT_SLACK and two binomial
    standard errors of the best setting's agreement (sqrt(p (1 - p) / n) over
    its n matched trials): differences below it are noise of the subset's size.
    Settings with engine errors, and settings whose sticking tip creeps more
    than CREEP_LIMIT (median), are left out unless every setting is.
    """
    ok = [r for r in results if r.agreement is not None and r.steps_per_trial is not None
          and r.xc_error_worst is not None]
    if not ok:
        return None, "no setting has measurements"
    clean = [r for r in ok if r.errors == 0] or ok
    # a tip that slides where the analytic one sticks is wrong mechanics even when the outcomes agree
    clean = [r for r in clean if r.creep_median is None or r.creep_median <= CREEP_LIMIT] or clean
    top = max(clean, key=lambda r: r.agreement)
    slack = max(AGREEMENT_SLACK, 2.0 * math.sqrt(top.agreement * (1.0 - top.agreement) / max(top.trials, 1)))
    best_worst = min(r.xc_error_worst for r in clean)
    good = [r for r in clean if r.agreement >= top.agreement - slack - 1e-12
            and r.xc_error_worst <= best_worst + XC_SLACK + 1e-12]
    pick = min(good, key=lambda r: (r.steps_per_trial, -r.agreement))
    why = (f"the cheapest ({pick.steps_per_trial:.0f} substeps per trial) of the {len(good)} settings without engine "
           f"errors, with a median tip creep of at most {CREEP_LIMIT:g} l, whose outcome agreement is within {slack:.3f} (two standard errors over {top.trials} trials) of "
           f"the best ({top.agreement:.3f}, {top.name}) and whose worst (xc)max error is within {XC_SLACK:g} l of "
           f"the best worst error ({best_worst:.3f} l)")
    return pick.name, why


@dataclass(frozen=True)
class SensitivityStudy:
    subset: str
    design: str
    reading: str
    fingers: str
    results: tuple[SettingResult, ...]
    pareto: list[str]
    recommended: str | None
    why: str
    wall_s: float
    subset_text: str = ""
    refused: tuple[tuple[str, str], ...] = ()  # (setting, why) the engine options refuse: never run

    def ranked(self) -> list[SettingResult]:
        """Best first: outcome agreement, then median and worst (xc)max error, then cost."""
        key = lambda r: (-(r.agreement or 0.0), r.xc_error_median if r.xc_error_median is not None else 9.0,  # noqa: E731
                         r.xc_error_worst if r.xc_error_worst is not None else 9.0, r.steps_per_trial or math.inf)
        return sorted(self.results, key=key)

    def to_json(self) -> dict:
        return {"subset": self.subset, "design": self.design, "closure": self.reading, "fingers": self.fingers,
                "results": [r.to_json() for r in self.ranked()], "pareto": self.pareto,
                "recommended": self.recommended, "why": self.why, "wall_s": self.wall_s,
                "subset_text": self.subset_text, "factors": {k: list(v) for k, v in FACTORS.items()},
                "rule": {"agreement_slack": AGREEMENT_SLACK, "xc_slack": XC_SLACK},
                "refused": [{"setting": n, "why": w} for n, w in self.refused]}


def sensitivity(store: ResultStore, subset: Subset = SMALL, design: str = "oat", reading: ClosureReading = TWO_POINT,
                fingers: FingersOption = FingersOption.INDEPENDENT, only_settings: Sequence[str] | None = None,
                nthread: int = 0, stream=None) -> SensitivityStudy:
    """Run (what the store lacks of) the subset under every setting of the design, and measure each.

    only_settings: names of the settings to run (default: all of the design).
    nthread: the engine batch's threads (0: all CPUs).
    """
    stream = stream if stream is not None else sys.stderr
    reading, fingers = ClosureReading.parse(reading), FingersOption.parse(fingers)
    t0 = time.monotonic()
    grid, cells = subset.grid, subset.cells()
    runner = analytic_runner()
    s = run_sweep(grid, runner, store, Scenario(), stream=stream, only=cells)
    stream.write(s.line() + f" ({subset.describe()})\n")
    a_scans = load_scans(store, "analytic", grid, options=runner.options)
    a_ws = workspace(a_scans, reading, fingers, only=cells)
    chosen = settings(design)
    if only_settings:
        names = {x.name for x in chosen}
        unknown = [n for n in only_settings if n not in names]
        if unknown:
            raise ParameterError(f"settings {unknown} are not in the '{design}' design; valid: {sorted(names)}")
        chosen = [x for x in chosen if x.name in set(only_settings)]
    cases = _creep_specs(subset, Scenario(), subset.creep_cases)
    book = CostBook(store)
    results = []
    try:
        xcs = _window(subset, {c: (w.xc_max or 0.0) for c, w in a_ws.cells.items()})
        for i, setting in enumerate(chosen):
            summary = run_sweep(grid, _engine_runner(setting, book, (reading, fingers), nthread), store,
                                setting.scenario(), stream=stream, only=cells, xcs=xcs)
            stream.write(f"[{i + 1}/{len(chosen)}] {setting.name}: {summary.line()}\n")
            results.append(evaluate_setting(store, subset, setting, a_scans, a_ws, reading, fingers, cases, book,
                                            nthread))
    finally:
        book.close()
    name, why = recommend(results)
    return SensitivityStudy(subset.name, design, reading.name, fingers.value, tuple(results), pareto(results), name,
                            why, time.monotonic() - t0, subset.describe(), tuple(refused_settings(design)))
