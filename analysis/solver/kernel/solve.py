"""Solving one contact state at a travel: Newton's method on its one unknown, and continuation in substeps.

A state's solution is never a jump: the continuation (:mod:`.continuation`)
halves a step whose solution moves the finger by more than ``dth_max``.
"""

from __future__ import annotations

import math

from numba import njit

from .states import evaluate, has_unknown
from .tables import FN, P_DTH_MAX, Q, RES, TH1, TH2

NEWTON_TOL = 1e-13  # residual, relative to 1 + f_n


@njit(cache=True)
def solve(kind, q0, y, p, ref, out, work):
    """Solve state kind at travel y by Newton's method from q0 (a forward-difference derivative)."""
    if not has_unknown(kind):
        return evaluate(kind, q0, y, p, ref, out)
    q = q0
    if not evaluate(kind, q, y, p, ref, out):
        return False
    for _ in range(40):
        res = out[RES]
        if abs(res) <= NEWTON_TOL * (1.0 + abs(out[FN])):
            return True
        e = 1e-8
        if not evaluate(kind, q + e, y, p, ref, work):
            e = -e
            if not evaluate(kind, q + e, y, p, ref, work):
                return False
        slope = (work[RES] - res) / e
        if slope == 0.0 or not math.isfinite(slope):
            return False
        dq = min(0.05, max(-0.05, -res / slope))
        # backtrack where the state is undefined (the knee inside the circle, the tip out of reach)
        for _ in range(30):
            if evaluate(kind, q + dq, y, p, ref, out):
                break
            dq *= 0.5
        else:
            return False
        q += dq
        if abs(dq) < 1e-15:
            return abs(out[RES]) <= 1e3 * NEWTON_TOL * (1.0 + abs(out[FN]))
    return False


@njit(cache=True)
def reach(kind, sol, y0, y1, slope, p, ref, out, work):
    """Continue the solution sol at y0 to y1 in up to 16 even substeps, each started at q + slope dy.

    A far Newton start can fail, and near the knee the state is defined only in
    a thin band around the solution, so the start follows the known slope dq/dy.
    Each substep changes th1 and th2 by at most p[P_DTH_MAX].
    """
    dth_max = p[P_DTH_MAX]
    dy = y1 - y0
    for m in (1, 4, 16):
        q = sol[Q]
        th1 = sol[TH1]
        th2 = sol[TH2]
        ok = True
        for i in range(1, m + 1):
            if not solve(kind, q + slope * dy / m, y0 + dy * i / m, p, ref, out, work) or \
                    abs(out[TH1] - th1) > dth_max or abs(out[TH2] - th2) > dth_max:
                ok = False
                break
            q = out[Q]
            th1 = out[TH1]
            th2 = out[TH2]
        if ok:
            return True
    return False
