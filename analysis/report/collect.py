"""What the report shows, collected from the store: workspaces, agreement, claims, the reading study, overlays.

Nothing is solved again except the path-overlay trials, rerun on the analytic
solver at full path resolution (the store keeps decimated paths; an engine push
takes minutes on its own, so the engine's overlays are its stored paths).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from compliant_grasp.analysis import solver
from compliant_grasp.analysis.evaluation import (
    ClaimResult, Confusion, Scans, SnapReport, Strata, StudyRow, ThresholdCurve, Workspace, XcMaxAgreement,
    collect_snaps, confusion, evaluate, load_scans, named_cells, non_degenerate, reading_study, strata,
    strata_headline, threshold_curves, workspace, xc_max_agreement,
)
from compliant_grasp.analysis.runs import STOP
from compliant_grasp.analysis.store import ResultStore, StoredTrial
from compliant_grasp.models import (
    QUICK_GRID, ClosureReading, ContactSite, EngineScan, Finger, FingerDesign, FingersOption, GraspObject, JamRule,
    Link1Policy, Outcome, Scenario, SweepGrid,
)

from compliant_grasp.sim import mjwarp

from .held_grid import held_label

BACKENDS = ("analytic", "engine")
STREAMED = ("engine",)  # backends whose sweeps stream, each scan stopping at its first success under runs.STOP


OPTIMUM = (25.0, 45.0, 0.1, 0.9)


@dataclass
class ReportData:
    """Everything the report draws and writes, for one store and grid (default reading: two_point, push,
    independent, jam_rule=snap). ``conf``/``agreement`` and their ``_nd`` (non-degenerate designs only) twins
    and ``strata`` are None unless both backends have trials; ``snaps``: the snap and jam statistics, with the
    analytic push sweep under jam_rule=stop where stored."""

    grid: SweepGrid
    label: str
    quick: bool
    reading: ClosureReading
    fingers: FingersOption
    rows: dict[str, list[StoredTrial]]
    push: dict[str, Scans]
    default: dict[str, Workspace]
    conf: Confusion | None
    agreement: XcMaxAgreement | None
    conf_nd: Confusion | None
    agreement_nd: XcMaxAgreement | None
    claims: dict[str, list[ClaimResult]]
    head: str
    explanation: str
    study: list[StudyRow]
    study_agreement: dict
    curves: list[ThresholdCurve]
    cases: list[dict]
    engine_options: dict | None
    convergence: dict | None
    overlays_rerun: bool = field(default=True)
    strata: Strata | None = None
    snaps: SnapReport | None = None
    engine_scan: EngineScan = field(default_factory=EngineScan)
    engine_speeds: dict = field(default_factory=dict)
    engine_impl: str = "c"  # the engine implementation whose rows are the engine side (engine_label names it)


def engine_speeds(rows: list[StoredTrial], scans: Scans | None) -> dict:
    """How many engine trials each push speed produced [l/s -> count]: every stored row, and the trials the
    report's push scans are made of (a multi-fidelity scan holds both speeds)."""
    stored = dict(sorted(Counter(t.scenario.push_speed for t in rows).items()))
    return {"stored": stored, "in_push_scans": scans.trials_by_speed() if scans is not None else {}}


def _verdict(agreement, conf, claims_by_backend) -> tuple[str, str]:
    """(headline, explanation) of the whole run."""
    if agreement is None or not agreement.designs:
        return ("No verdict on the engine: the store holds no comparable trials of both backends.",
                "Run `compliant-grasp validate` to sweep both backends.")
    s2, s1, oa = agreement.share_002, agreement.share_001, conf.agreement
    if s2 >= 0.9 and oa >= 0.95:
        head = "The engine reproduces the analytic quasi-static mechanics on this grid."
    elif s2 >= 0.6 and oa >= 0.8:
        head = "The engine partly reproduces the analytic quasi-static mechanics on this grid."
    else:
        head = "The engine does not reproduce the analytic quasi-static mechanics on this grid."
    held = "; ".join(f"{b}: {sum(c.verdict is True for c in cs)} of {len(cs)} of the paper's claims hold"
                     for b, cs in claims_by_backend.items())
    text = (f"(xc)max agrees within 0.02 for {100 * s2:.1f} % of {agreement.designs} designs (within 0.01: "
            f"{100 * s1:.1f} %); trial outcomes agree on {100 * oa:.1f} % of {conf.total} matched trials "
            f"(closure={conf.reading}, fingers={conf.fingers}). Under that default reading, {held}.")
    return head, text


def _non_degenerate_sentence(conf_nd: Confusion, agreement_nd: XcMaxAgreement) -> str:
    return (f" Leaving out the degenerate designs (phi1 = 0 or phi2 = 0, problem.md section 2 item 5): "
            f"(xc)max within 0.02 for {100 * agreement_nd.share_002:.1f} % of {agreement_nd.designs} "
            f"designs (within 0.01: {100 * agreement_nd.share_001:.1f} %), outcomes agree on "
            f"{100 * conf_nd.agreement:.1f} % of {conf_nd.total} trials.")


def _study_agreement(study: list[StudyRow]) -> dict:
    """(policy, reading name, fingers) -> the (xc)max agreement of the analytic and engine rows of the study."""
    out = {}
    for r in (x for x in study if x.backend == "analytic" and x.jam_rule is JamRule.SNAP):
        partner = next((y for y in study if y.backend == "engine" and y.policy is r.policy
                        and y.reading == r.reading and y.fingers is r.fingers), None)
        if partner is not None:
            out[(r.policy, r.reading.name, r.fingers)] = xc_max_agreement(r.workspace, partner.workspace, 0)
    return out


def nearest_cell(grid: SweepGrid, cell: tuple) -> tuple:
    """The grid's design cell (phi1 [deg], phi2 [deg], k1/k2, r/l) nearest to cell: the nearest valid (phi1, phi2)
    pair (Euclidean in degrees), the nearest k1/k2 (in log) and r/l; ties go to the smaller value."""
    p1, p2 = min(grid.angles(), key=lambda a: ((a[0] - cell[0]) ** 2 + (a[1] - cell[1]) ** 2, a))
    k = min(grid.k_ratios, key=lambda v: (abs(math.log(v / cell[2])), v))
    r = min(grid.radii, key=lambda v: (abs(v - cell[3]), v))
    return (p1, p2, k, r)


def _design_text(cell: tuple) -> str:
    return f"({cell[0]:g}, {cell[1]:g}), k1/k2 {cell[2]:g}, r/l {cell[3]:g}"


NAMED_OVERLAYS = (("paper optimum", OPTIMUM, "max"),
                  ("Figure 5 example", (10.0, 25.0, 0.1, 0.9), "beyond"),
                  ("Figure 5 example", (25.0, 40.0, 0.1, 0.9), "beyond"),
                  ("tip-sticking region", (35.0, 45.0, 10.0, 0.9), "beyond"),
                  ("small object", (25.0, 45.0, 0.1, 0.1), "max"))


def _overlay_cases(scans: dict[str, Scans], default: dict) -> list[dict]:
    """Representative trials: (title, design cell, xc), each named design replaced by the nearest design of the
    grid the store was swept on (the title says so), at its (xc)max or its first xc beyond; one case per
    (cell, xc)."""
    ws = default.get("analytic")
    a = scans.get("analytic")
    if ws is None or a is None:
        return []
    picks = []
    for what, named, where in NAMED_OVERLAYS:
        cell = nearest_cell(ws.grid, named)
        w = ws.cells.get(cell)
        xc = None if w is None else (w.xc_max if where == "max" else w.xc_beyond)
        if xc is None or any(c == cell and x == xc for _, c, x in picks):
            continue
        name = f"{what} {_design_text(named)}"
        if cell != named:
            name += f",\nnearest grid design {_design_text(cell)}"
        picks.append((f"{name}, {'at (xc)max' if where == 'max' else 'just outside'} xc {xc:g}", cell, xc))
    link1 = [(c, xc, t) for c, trials in a.cells.items() if c[2] == 1.0 and c[3] == 0.5
             for xc, t in trials.items() if t.right.first_contact is ContactSite.LINK1 and t.right.travel > 0.05]
    if link1:
        c, xc, _ = sorted(link1, key=lambda z: (z[0], -z[1]))[len(link1) // 2]
        picks.append((f"link-1 first contact ({c[0]:g}, {c[1]:g}), k1/k2 1, r/l 0.5, xc {xc:g}", c, xc))
    return [{"title": t, "cell": c, "xc": xc} for t, c, xc in picks]


def _overlay_results(cases: list[dict], scans: dict[str, Scans], reading, rerun: bool,
                     store: ResultStore) -> list[dict]:
    """Fill each case with both backends' deciding finger: the analytic one rerun at full resolution when
    asked, the engine's (and otherwise the analytic's) from the store."""
    specs = [(FingerDesign(c["cell"][0], c["cell"][1], c["cell"][2]), GraspObject(c["cell"][3], c["xc"]), Scenario())
             for c in cases]
    runs = {"analytic": [solver.run_trial(*s) for s in specs]} if rerun else {}
    out = []
    for i, c in enumerate(cases):
        case = {"title": c["title"]}
        finger = None
        for b in BACKENDS:
            t = runs[b][i] if b in runs else None
            if t is None and b in scans:
                stored = scans[b].trial(c["cell"], c["xc"])
                stored = store.get(stored.key) if stored is not None else None  # with its (decimated) paths
                t = stored.trial() if stored is not None else None
            if t is None:
                continue
            outcome, f = t.outcome_under(reading, FingersOption.INDEPENDENT)
            finger = finger or f
            case[b] = t.right if finger is Finger.RIGHT else t.left
            case[b + "_outcome"] = "error" if outcome is None else outcome.value
        out.append(case)
    return out


def gallery_examples(store: ResultStore, grid: SweepGrid) -> dict:
    """{Outcome: (design, obj)} for the videos: per outcome, a trial of the analytic sweep at r/l = 0.9."""
    scans = load_scans(store, "analytic", grid)
    ws = workspace(scans)
    out = {}
    r = 0.9 if 0.9 in grid.radii else grid.radii[-1]
    for (p1, p2, k, rr), w in sorted(ws.cells.items()):
        if rr != r or not w.complete:
            continue
        design = FingerDesign(p1, p2, k)
        if w.outcome_beyond is not None and w.outcome_beyond not in out and w.xc_beyond is not None:
            out[w.outcome_beyond] = (design, GraspObject(r, w.xc_beyond))
        if Outcome.SUCCESS not in out and w.xc_max is not None and p1 > 0 and p2 > 0:
            out[Outcome.SUCCESS] = (design, GraspObject(r, w.xc_max))
    return out


def _convergence(store: ResultStore) -> dict | None:
    """The engine's convergence study, cached next to the store (run once; a few dozen trials)."""
    path = Path(store.path).with_name("convergence.json") if store.path != ":memory:" else None
    if path is None or not path.exists():
        return None
    conv = json.loads(path.read_text())
    cert = path.with_name("speed_certificate") / "certificate.json"
    if cert.exists():
        conv["speed_certificate"] = json.loads(cert.read_text())
    return conv


def engine_backend(engine_impl: str = "c") -> str:
    """The backend name the engine's rows of an implementation (``c``, ``mjwarp``) are stored under."""
    return mjwarp.BACKEND if engine_impl == "mjwarp" else "engine"


def engine_label(engine_impl: str = "c") -> str:
    """How the report names the engine implementation it shows."""
    return ("engine implementation: MuJoCo Warp (backend mjwarp, float32)" if engine_impl == "mjwarp"
            else "engine implementation: MuJoCo's C engine")


def report_scans(store: ResultStore, backend: str, grid: SweepGrid, policy: Link1Policy,
                 rows: list[StoredTrial] | None = None, jam_rule: JamRule = JamRule.SNAP,
                 engine_scan: EngineScan = EngineScan(), engine_impl: str = "c") -> Scans:
    """A backend's scans as the report counts them, at the scenario's push speed.

    A streamed scan holds its trials up to and including its first success under :data:`runs.STOP` (what
    the sweep stored beyond it depends on scheduling); a multi-fidelity engine scan holds what its plan is
    made of (:func:`evaluation.load_scans` with ``plan``). The named designs' push scans are whole, at the
    scenario's speed (:func:`jobs.run_sweeps`).
    """
    speed = Scenario().push_speed
    if backend not in STREAMED:
        return load_scans(store, backend, grid, policy, trials=rows, jam_rule=jam_rule, push_speed=speed)
    whole = named_cells(grid) if policy is Link1Policy.PUSH else ()
    return load_scans(store, engine_backend(engine_impl), grid, policy, trials=rows, cut=STOP, whole=whole,
                      jam_rule=jam_rule, push_speed=speed, plan=engine_scan)


def collect(store: ResultStore, grid: SweepGrid, rerun_overlays: bool = True,
            engine_scan: EngineScan = EngineScan(), engine_impl: str = "c") -> ReportData:
    """Load and evaluate everything the report needs from the store.

    engine_impl: which engine implementation's rows the report's engine side is (``c``: backend ``engine``,
    ``mjwarp``: backend ``mjwarp``); the two are never mixed, and the label names the one shown.

    engine_scan: how the engine's sweep scanned (a multi-fidelity scan is read as its plan makes it up).

    rerun_overlays: rerun the overlay trials on the analytic solver for full-resolution paths
        (otherwise, and always for the engine, the stored decimated paths are drawn).
    """
    reading, fingers = ClosureReading(None), FingersOption.INDEPENDENT
    rows = {b: store.trials(engine_backend(engine_impl) if b == "engine" else b) for b in BACKENDS}
    scans = {(b, p): report_scans(store, b, grid, p, rows[b], engine_scan=engine_scan, engine_impl=engine_impl)
             for b in BACKENDS if rows[b] for p in Link1Policy}
    by_rule = {(b, p, JamRule.SNAP): s for (b, p), s in scans.items()}
    if rows["analytic"]:  # the analytic push sweep under jam_rule=stop, set beside the default rule
        stop = report_scans(store, "analytic", grid, Link1Policy.PUSH, rows["analytic"], JamRule.STOP)
        if stop.n_trials:
            by_rule[("analytic", Link1Policy.PUSH, JamRule.STOP)] = stop
    push = {b: s for (b, p), s in scans.items() if p is Link1Policy.PUSH}
    default = {b: workspace(s, reading, fingers) for b, s in push.items()}
    conf = agreement = conf_nd = agreement_nd = None
    both = len(push) == 2
    if both:
        conf = confusion(push["analytic"], push["engine"], reading, fingers)
        agreement = xc_max_agreement(default["analytic"], default["engine"], n_largest=15)
        conf_nd = confusion(push["analytic"], push["engine"], reading, fingers, keep=non_degenerate)
        agreement_nd = xc_max_agreement(default["analytic"], default["engine"], n_largest=15, keep=non_degenerate)
    claims = {b: evaluate(ws) for b, ws in default.items()}
    head, explanation = _verdict(agreement, conf, claims)
    if agreement_nd is not None and agreement_nd.designs:
        explanation += _non_degenerate_sentence(conf_nd, agreement_nd)
    st = strata(push["analytic"], push["engine"], default["analytic"], default["engine"], reading, fingers) \
        if both else None
    if st is not None:  # the headline says where the engine reproduces the mechanics, stratum by stratum
        s_head, s_text = strata_headline(st)
        head, explanation = s_head, f"{s_text} All strata together: {head[0].lower()}{head[1:]} {explanation}"
    study = reading_study([s for s in by_rule.values() if s.n_trials])
    engine = push.get("engine")
    return ReportData(
        grid=grid, label=held_label(rows, grid), quick=grid == QUICK_GRID, reading=reading, fingers=fingers, rows=rows,
        push=push, default=default, conf=conf, agreement=agreement, conf_nd=conf_nd, agreement_nd=agreement_nd,
        claims=claims, head=head, explanation=explanation, study=study,
        study_agreement=_study_agreement(study) if both else {},
        curves=[c for s in push.values() for c in threshold_curves(s)],
        cases=_overlay_results(_overlay_cases(push, default), push, reading, rerun_overlays, store),
        engine_options=json.loads(engine.options) if engine is not None and engine.options else None,
        convergence=_convergence(store), overlays_rerun=rerun_overlays,
        strata=st, snaps=collect_snaps(store, by_rule, reading, fingers),
        engine_scan=engine_scan, engine_speeds=engine_speeds(rows["engine"], engine) if rows["engine"] else {},
        engine_impl=engine_impl,
    )
