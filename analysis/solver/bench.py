"""``compliant-grasp bench --what analytic``: the analytic solver's speed on the paper's whole grid.

The figures: trials per second and the wall time of the full grid (every cell
scanned from outside in to its first success under the default reading), at
the step size the certification (:func:`.analytic_sweep.certify_step`) checks.
"""

from __future__ import annotations

import os
import time

from compliant_grasp.models import FingerDesign, Scenario, SweepGrid

from .grid_scan import certify_step, run_grid
from .trials import DEFAULT_OPTIONS, SolverOptions, push_right


def bench(grid: SweepGrid = SweepGrid(), workers: int | None = None, options: SolverOptions = DEFAULT_OPTIONS,
          certify: bool = False) -> dict:
    """Time the full grid (and with certify, compare it with the halved step); a JSON-ready dict."""
    t0 = time.perf_counter()
    push_right(FingerDesign(25.0, 45.0, 0.1), 0.9, 0.4, Scenario())  # compiles or loads the kernel
    load_s = time.perf_counter() - t0
    scans, summary = run_grid(grid, options=options, workers=workers)
    out = {
        "what": "analytic",
        "cells": summary.cells,
        "trials": summary.trials,
        "full_grid_seconds": round(summary.seconds, 3),
        "trials_per_s": round(summary.trials_per_s, 1),
        "workers": workers or os.cpu_count() or 1,
        "kernel_load_seconds": round(load_s, 3),
        "h_max": options.h_max,
        "dth_max_deg": options.dth_max_deg,
        "phi_step_deg": grid.phi_step_deg,
    }
    if certify:
        cert = certify_step(grid, options, workers=workers)
        out.update({
            "certified": cert.certified,
            "compared_trials": cert.trials,
            "outcome_changes": len(cert.outcome_changes),
            "xcmax_changes": len(cert.xcmax_changes),
            "max_dtheta_two_point_deg": cert.max_dtheta_deg,
            "changes": [f"phi1={d.phi1_deg:g} phi2={d.phi2_deg:g} k={d.k_ratio:g} r={r:g} xc={xc:g} {finger}: "
                        f"{a} -> {b}" for d, r, xc, finger, a, b in cert.outcome_changes[:20]],
        })
    return out
