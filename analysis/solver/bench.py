"""``compliant-grasp bench --what analytic --certify``: the analytic solver's step certificate on a grid.

The grid is scanned at the solver's step size and at half of it
(:func:`.grid_scan.certify_step`), and what changes is reported.
"""

from __future__ import annotations

from compliant_grasp.models import SweepGrid

from .grid_scan import certify_step
from .trials import DEFAULT_OPTIONS, SolverOptions


def certify(grid: SweepGrid = SweepGrid(), workers: int | None = None, options: SolverOptions = DEFAULT_OPTIONS) -> dict:
    """The grid at the step and at half the step: whether outcomes and (xc)max agree; a JSON-ready dict."""
    cert = certify_step(grid, options, workers=workers)
    return {
        "h_max": options.h_max,
        "dth_max_deg": options.dth_max_deg,
        "certified": cert.certified,
        "compared_trials": cert.trials,
        "outcome_changes": len(cert.outcome_changes),
        "xcmax_changes": len(cert.xcmax_changes),
        "max_dtheta_two_point_deg": cert.max_dtheta_deg,
        "changes": [f"phi1={d.phi1_deg:g} phi2={d.phi2_deg:g} k={d.k_ratio:g} r={r:g} xc={xc:g} {finger}: "
                    f"{a} -> {b}" for d, r, xc, finger, a, b in cert.outcome_changes[:20]],
    }
