"""The engine's two implementations compared: MuJoCo Warp against the C engine and against the analytic solver.

On the trials a store holds for all three backends (``analytic``, ``engine``:
the C engine, ``mjwarp``), per stratum (:mod:`analysis.evaluation.strata`:
quasi-static, snap, degenerate): outcome agreement over matched trials, and
(xc)max agreement over the designs whose scans are complete on both sides,
both exact (equal) and within 0.01 and 0.02 l. Then every matched trial whose
MJWarp outcome differs from the C engine's, with its stratum, whether the C
engine's own scan changes outcome within one xc step of it (a scan's edge),
and the float32 experiment's verdict on it (:mod:`.float32_flips`: the C
engine rerun with the object one float32 step away; ``float32`` when the C
engine's own outcome then flips the same way). Every design whose MJWarp
(xc)max differs from the C engine's is listed with the flips of its scan and
the class of the one that decides it (at the larger (xc)max). MJWarp's differences from the analytic solver are
split into those the C engine shares (the engine's, reported in the main
comparison) and MJWarp's own.

The engine's scans stream (each stops at its first success), so both engine
backends are cut there alike.
"""

from __future__ import annotations

from compliant_grasp.analysis.evaluation.compare import xc_max_agreement
from compliant_grasp.analysis.evaluation.strata import STRATA, edge_snapped, strata, trial_stratum
from compliant_grasp.analysis.evaluation.workspace import load_scans, workspace
from compliant_grasp.analysis.runs import STOP
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import TWO_POINT, ClosureReading, FingersOption, Link1Policy, Scenario, SweepGrid
from compliant_grasp.sim import mjwarp

from .float32_flips import CLASSES, ENGINE_ERROR, FLOAT32, UNEXPLAINED, float32_experiment, run_c_engine

PAIRS = ((mjwarp.BACKEND, "engine"), (mjwarp.BACKEND, "analytic"), ("engine", "analytic"))
STREAMED = ("engine", mjwarp.BACKEND)
NOT_TESTED = "not_tested"  # a flip whose float32 experiment was not run (run_c=None)


def _scans(store: ResultStore, backend: str, grid: SweepGrid, policy: Link1Policy):
    cut = STOP if backend in STREAMED else None
    return load_scans(store, backend, grid, policy, cut=cut, push_speed=Scenario().push_speed)


def _deciding_snapped(scans, t, reading, fingers) -> bool:
    """Whether the finger that decides the trial's outcome under the reading snapped in its push."""
    finger = scans.outcome(t, reading, fingers)[1]
    return bool((t.right if finger.value == "right" else t.left).snaps)


def _at_edge(scans, cell, xc: float, reading, fingers) -> bool:
    """Whether the backend's outcome of cell changes between xc and a neighbouring grid value it holds."""
    here = scans.trial(cell, xc)
    if here is None:
        return False
    step = scans.grid.xc_step
    mine = scans.outcome(here, reading, fingers)[0]
    for other in (xc - step, xc + step):
        t = scans.trial(cell, round(other, 9))
        if t is not None and scans.outcome(t, reading, fingers)[0] != mine:
            return True
    return False


def _name(outcome) -> str:
    return getattr(outcome, "value", "error")


def _differing(a, b, reading, fingers):
    """(cell, xc, trial of a, trial of b, outcome of a, outcome of b) for every matched trial whose outcomes
    differ, cells and scans in order."""
    for cell, xc, ta, tb in a.matched(b, ordered=True):
        oa, ob = a.outcome(ta, reading, fingers)[0], b.outcome(tb, reading, fingers)[0]
        if oa != ob:
            yield cell, xc, ta, tb, _name(oa), _name(ob)


def outcome_differences(a, b, reading: ClosureReading, fingers: FingersOption) -> list[dict]:
    """Every matched trial whose outcomes differ between a and b, with its stratum and edge flag (on b)."""
    out = []
    for cell, xc, ta, tb, oa, ob in _differing(a, b, reading, fingers):
        snapped = _deciding_snapped(a, ta, reading, fingers) or _deciding_snapped(b, tb, reading, fingers)
        out.append({"cell": list(cell), "xc": xc, a.backend: oa, b.backend: ob, "stratum": trial_stratum(cell, snapped),
                    "at_scan_edge": _at_edge(b, cell, xc, reading, fingers)})
    return out


def _explained_flips(warp, c, reading, fingers, run_c) -> list[dict]:
    """MJWarp's outcome differences from the C engine, each with the float32 experiment's verdict."""
    flips = outcome_differences(warp, c, reading, fingers)
    if run_c is None:
        return [{**f, "explanation": NOT_TESTED} for f in flips]
    rows = [c.trial(tuple(f["cell"]), f["xc"]) for f in flips]
    tested = float32_experiment(
        ({**f, "design": t.design, "obj": t.obj, "scenario": t.scenario, "options": t.options}
         for f, t in zip(flips, rows)), reading, fingers, run_c)
    return [{k: v for k, v in f.items() if k not in ("design", "obj", "scenario", "options")} for f in tested]


def _cell_class(flips: list[dict]) -> str:
    """A design's (xc)max difference class from the flips that decide it: float32 when every one is."""
    kinds = {f["explanation"] for f in flips}
    if not kinds:
        return UNEXPLAINED
    if kinds <= {FLOAT32}:
        return FLOAT32
    if NOT_TESTED in kinds:
        return NOT_TESTED
    return ENGINE_ERROR if kinds <= {FLOAT32, ENGINE_ERROR} else UNEXPLAINED


def _xc_max_by_stratum(a, b, wa, wb, reading, fingers) -> dict[str, dict]:
    """Per stratum: designs compared by (xc)max (both scans complete) and those whose (xc)max is equal."""
    out = {s: {"designs": 0, "equal": 0} for s in STRATA}
    for cell, ca in wa.cells.items():
        cb = wb.cells.get(cell)
        if cb is None or not (ca.complete and cb.complete):
            continue
        snapped = edge_snapped(a, wa, cell, reading, fingers) or edge_snapped(b, wb, cell, reading, fingers)
        s = out[trial_stratum(cell, snapped)]
        s["designs"] += 1
        s["equal"] += abs(ca.value - cb.value) <= 1e-6  # 1e-6 absorbs the float rounding of grid values
    return out


def _pair(scans, spaces, a, b, reading, fingers) -> dict:
    st = strata(scans[a], scans[b], spaces[a], spaces[b], reading, fingers).to_json()["strata"]
    exact = _xc_max_by_stratum(scans[a], scans[b], spaces[a], spaces[b], reading, fingers)
    for s in st:
        s["xc_max_equal"] = exact[s["stratum"]]["equal"]
    xc = xc_max_agreement(spaces[a], spaces[b], n_largest=10_000)
    return {"first": a, "second": b, "strata": st, "designs": xc.designs, "xc_max_equal": xc.designs - len(xc.largest),
            "xc_max_differences": [d.to_json() for d in xc.largest]}


def _design_differences(pair: dict, flips: list[dict]) -> list[dict]:
    """The MJWarp-vs-C (xc)max differences, each with the flips of its scan and the class of the deciding one.

    Where two scans' (xc)max differ, the trial at the larger of the two succeeds on one side only: that flip
    decides the difference (the scans' other flips are between two failures, or lie beyond a cut), so its
    class is the design's.
    """
    out = []
    for d in pair["xc_max_differences"]:
        cell = [d["phi1_deg"], d["phi2_deg"], d["k_ratio"], d["r"]]
        mine = [f for f in flips if f["cell"] == cell]
        edge = max(x for x in d["xc_max"] if x is not None)
        deciding = [f for f in mine if abs(f["xc"] - edge) < 1e-9]
        out.append({**d, "flips": [f["xc"] for f in mine], "deciding_flip": edge if deciding else None,
                    "explanation": _cell_class(deciding)})
    return out


def _versus_analytic(scans, reading, fingers) -> dict:
    """MJWarp's outcome differences from the analytic solver: those the C engine shares, and MJWarp's own."""
    warp, c = scans[mjwarp.BACKEND], scans["engine"]
    shared, own = 0, []
    for cell, xc, tw, _, ow, oa in _differing(warp, scans["analytic"], reading, fingers):
        tc = c.trial(cell, xc)
        oc = None if tc is None else _name(c.outcome(tc, reading, fingers)[0])
        if oc == ow:
            shared += 1
        else:
            own.append({"cell": list(cell), "xc": xc, mjwarp.BACKEND: ow, "analytic": oa, "engine": oc})
    return {"shared_with_c": shared, "mjwarp_only": own}


def _summary(first_pair: dict, flips: list[dict], designs: list[dict]) -> dict:
    nd = [s for s in first_pair["strata"] if s["stratum"] != "degenerate"]
    matched, agreeing = sum(s["matched_trials"] for s in nd), sum(s["agreeing"] for s in nd)
    compared, equal = first_pair["designs"], first_pair["xc_max_equal"]
    count = lambda rows: {k: sum(r["explanation"] == k for r in rows) for k in (*CLASSES, NOT_TESTED)}
    return {"non_degenerate_outcomes": {"matched": matched, "agreeing": agreeing,
                                        "share": agreeing / matched if matched else None},
            "xc_max": {"designs": compared, "equal": equal, "share": equal / compared if compared else None},
            "flips_by_explanation": count(flips), "designs_by_explanation": count(designs)}


def compare_implementations(store: ResultStore, grid: SweepGrid, reading: ClosureReading = TWO_POINT,
                            fingers: FingersOption = FingersOption.INDEPENDENT,
                            policy: Link1Policy = Link1Policy.PUSH, run_c=run_c_engine) -> dict:
    """Per-stratum agreement of each pair of PAIRS and every MJWarp-vs-C difference, explained (module text).

    run_c: runs the float32 experiment's C-engine trials (:data:`.float32_flips.CRunner`); None skips the
        experiment (every flip then reads ``not_tested``).
    """
    scans = {b: _scans(store, b, grid, policy) for b in ("analytic", "engine", mjwarp.BACKEND)}
    spaces = {b: workspace(s, reading, fingers) for b, s in scans.items()}
    pairs = [_pair(scans, spaces, a, b, reading, fingers) for a, b in PAIRS]
    flips = _explained_flips(scans[mjwarp.BACKEND], scans["engine"], reading, fingers, run_c)
    designs = _design_differences(pairs[0], flips)
    summary = _summary(pairs[0], flips, designs)
    return {"grid": {"phi_step_deg": grid.phi_step_deg, "k_ratios": list(grid.k_ratios), "radii": list(grid.radii),
                     "xc_step": grid.xc_step}, "closure": reading.name, "fingers": fingers.value,
            "link1_policy": policy.value, "stored_trials_loaded": {b: s.n_trials for b, s in scans.items()},
            "pairs": pairs, "summary": summary,
            "mjwarp_vs_c_non_degenerate": summary["non_degenerate_outcomes"],
            "mjwarp_vs_c_outcome_differences": flips, "mjwarp_vs_c_xc_max_differences": designs,
            "mjwarp_vs_analytic": _versus_analytic(scans, reading, fingers)}


def holds_both_implementations(store: ResultStore) -> bool:
    """Whether the store holds rows of both engine implementations (the report's comparison then appears)."""
    return store.count(mjwarp.BACKEND) > 0 and store.count("engine") > 0
