"""The critical friction of a contact set: the least mu giving force closure (problem.md section 8).

The closures are those of :mod:`models.grasp_theory`; this module bisects the
friction cone's half-angle on them. Force closure is monotone in mu (a wider
cone holds the narrower one), so a bisection on the exact tests is exact up
to its bracket.
"""

from __future__ import annotations

import math

import numpy as np

from .grasp_theory import MU_CEILING, _contacts, edge_wrenches, force_closed, forces_resisted, spans_by_hull

BISECTIONS = 32  # critical_mu's halvings of the cone half-angle bracket [0, atan(MU_CEILING)]: < 4e-10 rad


def critical_mu(points, normals, centre, r: float, torque: bool = True) -> float:
    """The least friction coefficient giving force closure, mu* [-]; inf when none up to :data:`MU_CEILING`.

    torque: True asks force closure (:func:`force_closed`); False asks that
    every force through the centre be resisted (:func:`forces_resisted`, the
    engine's rigid hold), which never needs more friction.

    Either closure is monotone in mu (a wider cone holds the narrower one), so
    the cone half-angle atan(mu) is bisected :data:`BISECTIONS` times on the
    exact closure test. Force closure is tested by the convex hull of the unit
    edge wrenches (:func:`spans_by_hull`, the same question as
    :func:`force_closed`'s LP at a fiftieth of its cost); the forces-only
    question by its LP. The result is an upper bound on mu*: a set counts as
    closed once the origin lies HULL_TOL inside the hull (the LP's margin
    LP_TOL, forces only), which leaves mu* high by less than 3 LP_TOL
    (1 + mu*^2) (the wedges of the tests).
    """
    _contacts(points, normals, centre, r)

    def exact(mu: float) -> bool:
        return bool((force_closed if torque else forces_resisted)(points, normals, centre, r, mu))

    def fast(mu: float) -> bool:
        w = edge_wrenches(points, normals, centre, r, mu)
        return spans_by_hull(w / np.linalg.norm(w, axis=1)[:, None])

    if not exact(MU_CEILING):
        return math.inf
    if exact(0.0):
        return 0.0
    lo, hi = _bisect(fast if torque else exact, 0.0, math.atan(MU_CEILING), BISECTIONS)
    if torque:  # the hull's bracket sits at the exact boundary; the LP's threshold lies just above it
        lo, hi = _lp_bracket(exact, lo, hi)
        lo, hi = _bisect(exact, lo, hi, BISECTIONS, width=BRACKET_RAD)
    return math.tan(hi)


BRACKET_RAD = 4e-10  # critical_mu's final bracket on the cone half-angle [rad]


def _bisect(closed, lo: float, hi: float, steps: int, width: float = 0.0) -> tuple[float, float]:
    """Halve [lo, hi] on the cone half-angle (closed at tan(hi), open at tan(lo)) steps times or to width."""
    for _ in range(steps):
        if hi - lo <= width:
            break
        mid = 0.5 * (lo + hi)
        if closed(math.tan(mid)):
            hi = mid
        else:
            lo = mid
    return lo, hi


def _lp_bracket(closed, lo: float, hi: float) -> tuple[float, float]:
    """Move hi up (doubling steps from 1e-9 rad) until the set is closed at tan(hi); lo stays open."""
    step = 1e-9
    while not closed(math.tan(hi)) and hi < math.atan(MU_CEILING):
        lo, hi, step = hi, min(hi + step, math.atan(MU_CEILING)), 2.0 * step
    return lo, hi
