"""The engine's two implementations compared: MuJoCo Warp against the C engine and against the analytic solver.

On the trials a store holds for all three backends (``analytic``, ``engine``:
the C engine, ``mjwarp``), per stratum (:mod:`analysis.evaluation.strata`:
quasi-static, snap, degenerate): outcome agreement over matched trials and
(xc)max agreement over the designs whose scans are complete on both sides;
plus every matched trial whose MJWarp outcome differs from the C engine's,
and every design whose (xc)max differs, each with its stratum and whether the
C engine's own scan changes outcome within one xc step of it (a scan's edge,
where a substep's difference in when a contact is seen can flip a trial).
The engine's scans stream (each stops at its first success), so both engine
backends are cut there alike.
"""

from __future__ import annotations

from compliant_grasp.analysis.evaluation.strata import strata, trial_stratum
from compliant_grasp.analysis.evaluation.compare import xc_max_agreement
from compliant_grasp.analysis.evaluation.workspace import load_scans, workspace
from compliant_grasp.analysis.runs import STOP
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import TWO_POINT, ClosureReading, FingersOption, Link1Policy, SweepGrid
from compliant_grasp.sim import mjwarp

PAIRS = ((mjwarp.BACKEND, "engine"), (mjwarp.BACKEND, "analytic"), ("engine", "analytic"))
STREAMED = ("engine", mjwarp.BACKEND)


def _scans(store: ResultStore, backend: str, grid: SweepGrid, policy: Link1Policy):
    cut = STOP if backend in STREAMED else None
    return load_scans(store, backend, grid, policy, cut=cut)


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


def outcome_differences(a, b, reading: ClosureReading, fingers: FingersOption) -> list[dict]:
    """Every matched trial whose outcomes differ between a and b, with its stratum and edge flag (on b)."""
    out = []
    for cell, xc, ta, tb in a.matched(b):
        oa, fa = a.outcome(ta, reading, fingers)
        ob, fb = b.outcome(tb, reading, fingers)
        if oa == ob:
            continue
        snapped = _deciding_snapped(a, ta, reading, fingers) or _deciding_snapped(b, tb, reading, fingers)
        out.append({"cell": list(cell), "xc": xc, a.backend: getattr(oa, "value", "error"),
                    b.backend: getattr(ob, "value", "error"), "stratum": trial_stratum(cell, snapped),
                    "at_scan_edge": _at_edge(b, cell, xc, reading, fingers)})
    return out


def compare_implementations(store: ResultStore, grid: SweepGrid, reading: ClosureReading = TWO_POINT,
                            fingers: FingersOption = FingersOption.INDEPENDENT,
                            policy: Link1Policy = Link1Policy.PUSH) -> dict:
    """Per-stratum agreement of each pair of PAIRS and every MJWarp-vs-C difference (see the module text)."""
    scans = {b: _scans(store, b, grid, policy) for b in ("analytic", "engine", mjwarp.BACKEND)}
    spaces = {b: workspace(s, reading, fingers) for b, s in scans.items()}
    pairs = []
    for a, b in PAIRS:
        st = strata(scans[a], scans[b], spaces[a], spaces[b], reading, fingers)
        xc = xc_max_agreement(spaces[a], spaces[b], n_largest=10_000)
        equal = xc.designs - len(xc.largest)
        pairs.append({"first": a, "second": b, "strata": st.to_json()["strata"], "designs": xc.designs,
                      "xc_max_equal": equal, "xc_max_differences": [d.to_json() for d in xc.largest]})
    flips = outcome_differences(scans[mjwarp.BACKEND], scans["engine"], reading, fingers)
    nd = [s for s in pairs[0]["strata"] if s["stratum"] != "degenerate"]
    matched_nd = sum(s["matched_trials"] for s in nd)
    agreeing_nd = sum(s["agreeing"] for s in nd)
    return {"grid": {"phi_step_deg": grid.phi_step_deg, "k_ratios": list(grid.k_ratios), "radii": list(grid.radii),
                     "xc_step": grid.xc_step}, "closure": reading.name, "fingers": fingers.value,
            "link1_policy": policy.value, "stored_trials_loaded": {b: s.n_trials for b, s in scans.items()},
            "pairs": pairs,
            "mjwarp_vs_c_non_degenerate": {"matched": matched_nd, "agreeing": agreeing_nd,
                                           "share": agreeing_nd / matched_nd if matched_nd else None},
            "mjwarp_vs_c_outcome_differences": flips}
