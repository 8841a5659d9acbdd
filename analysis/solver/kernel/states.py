"""The contact states of a pushed finger (problem.md section 2): each state's equations, entry and exits.

Each state reduces to at most one unknown q; its residual is zero on its
equilibrium branch. The events are checked in the order of the table's
columns, common ones first (:func:`violation`); an event's exit is the state
the path goes on in (:func:`exit_state`) or the push's ending
(:mod:`.continuation`).

=============  =========  =====================================  ==================  =====================
state          unknown q  residual                               events (own)        exits
=============  =========  =====================================  ==================  =====================
TIP_STICK      none       none: IK of the stuck point C + d0     passed, to link 2,  cone -> TIP_SLIDE,
                                                                 cone                to link 2 -> ROLL
TIP_SLIDE      b          f_t - sigma mu f_n                     f_n, passed, to     slip -> TIP_STICK,
                                                                 link 2, slip        to link 2 -> SLIDE
LINK2_ROLL     a1         s2 - s2_0 - r (a2 - a2_0)              to tip, knee, cone  cone -> LINK2_SLIDE,
                                                                                     to tip -> TIP_STICK,
                                                                                     knee -> LINK1_SLIDE
LINK2_SLIDE    a1         k1 th1 + f_n (cos g + s2) - f_t sin g  f_n, to tip, knee,  slip -> LINK2_ROLL,
                                                                 slip                to tip -> TIP_SLIDE,
                                                                                     knee -> LINK1_SLIDE
LINK1_SLIDE    none       none: th2 = 0, the tangent from base   f_n, knee           knee -> LINK2_ROLL
=============  =========  =====================================  ==================  =====================

Every state also ends at the common events, checked first: a1 = 0 or pi (the
deflection limit), a second contact on the other link (two-point contact),
and, for a sliding state, f_n < 0 (released); the object passing the tip
releases it too. Where a state's equations have no solution, or a slip rate
none (EV_NO_SOLUTION), the equilibrium is lost. The states' equations:

- tip sticking: the tip stays on one material point of the object, so the
  configuration is the two-link inverse kinematics of a known point;
- tip sliding: the tip is ``C + r (sin b, -cos b)``, the configuration its
  inverse kinematics, and the torque balance must give ``f_t = sigma mu f_n``;
- link 2: link 2 is the tangent from joint 2 to the circle, ``f_n = -k2 th2 /
  s2`` (friction has no moment about joint 2), and either the rolling
  constraint or the base torque balance with ``f_t = sigma mu f_n`` fixes a1;
- link 1: ``th2 = 0`` (no moment about joint 2) and link 1 is the tangent
  from the base, in closed form; friction along link 1 passes through the
  base, so it never changes the equilibrium, and rolling would
  over-constrain the one degree of freedom left: the contact always slides.

Sign conventions: ``n`` is the unit normal from the object's centre to the
contact (the direction of the normal force on the finger), ``t = rot90(n)``
(along a link, towards its far end), ``f_n = F . n``, ``f_t = F . t``. The
object's centre is ``(xc, yc0 - y)`` after travel y.
"""

from __future__ import annotations

import math

from numba import njit

from .geometry import second_gap, tip_ik, wrap
from .tables import (
    A1, A2, AUX, EV_A1_PI, EV_A1_ZERO, EV_CONE, EV_FN, EV_LINK1_KNEE, EV_LINK2_KNEE, EV_LINK2_TO_TIP, EV_NONE,
    EV_NO_SOLUTION, EV_PASSED, EV_SECOND, EV_SLIP, EV_TIP_TO_LINK2, FN, FT, LINK1_SLIDE, LINK2_ROLL, LINK2_SLIDE,
    P_MU, P_PHI1, P_PHI2, P_KR, P_R, P_XC, P_YC0, PX, PY, Q, R_A0, R_BRANCH, R_D0X, R_D0Y, R_GRACE, R_S0, R_SIGMA,
    RES, SITE_LINK1, SITE_LINK2, SITE_TIP, SLIPC, TH1, TH2, TIP_SLIDE, TIP_STICK,
)

GEOM_TOL = 1e-12  # geometric event tolerance [l, rad]
SLIP_TOL = 1e-9  # a slip rate [l per l of travel] below this is no slip


@njit(cache=True)
def _fill(out, th1, th2, a1, a2, fn, ft):
    out[TH1] = th1
    out[TH2] = th2
    out[A1] = a1
    out[A2] = a2
    out[FN] = fn
    out[FT] = ft
    return True


# --- The tip: sticking and sliding ---

@njit(cache=True)
def tip_force(a1, a2, th1, th2, nx, ny, p):
    """Contact force at the tip from the torque balance: ok, f_n, f_t (normal n = (nx, ny)).

    k1 th1 = (T x F)_z and k2 th2 = ((T - J) x F)_z, a 2x2 system of
    determinant sin(a2 - a1); a straight finger carries only a zero load.
    """
    c2 = math.cos(a2)
    s2 = math.sin(a2)
    tx = math.cos(a1) + c2
    ty = math.sin(a1) + s2
    t1 = p[P_KR] * th1
    det = tx * s2 - ty * c2
    if abs(det) < 1e-13:
        if abs(t1) + abs(th2) < 1e-13:
            return True, 0.0, 0.0
        return False, 0.0, 0.0
    fx = (t1 * c2 - tx * th2) / det
    fy = (s2 * t1 - ty * th2) / det
    return True, fx * nx + fy * ny, -fx * ny + fy * nx


@njit(cache=True)
def _tip(kind, q, y, p, ref, out):
    """The tip states' equations: the tip at the stuck point (stick) or at contact angle b = q (slide)."""
    r = p[P_R]
    cx = p[P_XC]
    cy = p[P_YC0] - y
    if kind == TIP_STICK:
        tx = cx + ref[R_D0X]
        ty = cy + ref[R_D0Y]
    else:
        tx = cx + r * math.sin(q)
        ty = cy - r * math.cos(q)
    ok, a1, a2 = tip_ik(tx, ty, ref[R_BRANCH])
    if not ok:
        return False
    gam = a2 - a1
    th1 = wrap(a1 - p[P_PHI1])
    a1 = p[P_PHI1] + th1
    a2 = a1 + gam
    th2 = gam - p[P_PHI2]
    nx = (tx - cx) / r
    ny = (ty - cy) / r
    ok, fn, ft = tip_force(a1, a2, th1, th2, nx, ny, p)
    if not ok:
        return False
    b = math.atan2(nx, -ny)
    out[AUX] = b
    if kind == TIP_SLIDE:
        out[RES] = ft - ref[R_SIGMA] * p[P_MU] * fn
        out[SLIPC] = r * b
    else:
        out[SLIPC] = 0.0
    out[PX] = tx
    out[PY] = ty
    return _fill(out, th1, th2, a1, a2, fn, ft)


@njit(cache=True)
def _tip_exit(sol):
    """The tip's own geometric events: the object passed the tip, or the contact moved onto link 2."""
    b = sol[AUX]
    if b < -0.5 * math.pi - GEOM_TOL or b < sol[A2] - math.pi - GEOM_TOL:
        return EV_PASSED
    if b > sol[A2] + GEOM_TOL:
        return EV_TIP_TO_LINK2
    return EV_NONE


# --- Link 2: rolling and sliding ---

@njit(cache=True)
def _link2(kind, q, y, p, ref, out):
    """Link 2's states' equations: a1 = q, link 2 the tangent from joint 2 to the circle."""
    r = p[P_R]
    cx = p[P_XC]
    cy = p[P_YC0] - y
    a1 = q
    th1 = a1 - p[P_PHI1]
    jx = math.cos(a1)
    jy = math.sin(a1)
    dx = cx - jx
    dy = cy - jy
    d2 = dx * dx + dy * dy
    if d2 <= r * r * (1.0 + 1e-12):
        return False
    d = math.sqrt(d2)
    gam = wrap(math.atan2(dy, dx) - math.asin(r / d) - a1)
    a2 = a1 + gam
    th2 = gam - p[P_PHI2]
    s = math.sqrt(d2 - r * r)
    fn = -th2 / s
    sg = math.sin(gam)
    cg = math.cos(gam)
    if kind == LINK2_ROLL:
        out[RES] = s - ref[R_S0] - r * (a2 - ref[R_A0])
        # k1 th1 = -fn (cos(gam) + s) + ft sin(gam): a straight finger's friction has no moment either
        ft = (p[P_KR] * th1 + fn * (cg + s)) / sg if abs(sg) > 1e-12 else math.inf
    else:
        ft = ref[R_SIGMA] * p[P_MU] * fn
        out[RES] = p[P_KR] * th1 + fn * (cg + s) - ft * sg
    out[AUX] = s
    out[SLIPC] = r * a2 - s
    out[PX] = jx + s * math.cos(a2)
    out[PY] = jy + s * math.sin(a2)
    return _fill(out, th1, th2, a1, a2, fn, ft)


@njit(cache=True)
def _link2_exit(sol):
    """Link 2's own geometric events: the contact passed the tip, or reached the knee."""
    if sol[AUX] > 1.0 + GEOM_TOL:
        return EV_LINK2_TO_TIP
    if sol[AUX] < 1e-9:
        return EV_LINK2_KNEE
    return EV_NONE


# --- Link 1: sliding ---

@njit(cache=True)
def _link1(y, p, out):
    """Link 1's state's equations: th2 = 0 and link 1 the tangent from the base, in closed form."""
    r = p[P_R]
    mu = p[P_MU]
    cx = p[P_XC]
    cy = p[P_YC0] - y
    r2 = cx * cx + cy * cy
    if r2 <= r * r * (1.0 + 1e-12):
        return False
    rr = math.sqrt(r2)
    th1 = wrap(math.atan2(cy, cx) - math.asin(r / rr) - p[P_PHI1])
    a1 = p[P_PHI1] + th1
    th2 = 0.0
    a2 = a1 + p[P_PHI2]
    s = math.sqrt(r2 - r * r)
    fn = -p[P_KR] * th1 / s
    # slip of link 1's material point over the object, d(r a1 - s)/dy, in closed form
    rate = r * (-cx / r2 - r * cy / (r2 * s)) + cy / s
    ft = 0.0 if rate == 0.0 else -math.copysign(mu * fn, rate)
    out[AUX] = s
    out[SLIPC] = r * a1 - s
    out[PX] = s * math.cos(a1)
    out[PY] = s * math.sin(a1)
    return _fill(out, th1, th2, a1, a2, fn, ft)


@njit(cache=True)
def _link1_exit(sol):
    """Link 1's own geometric event: the contact reached the knee."""
    if sol[AUX] > 1.0 + GEOM_TOL:
        return EV_LINK1_KNEE
    return EV_NONE


# --- Every state ---

@njit(cache=True)
def has_unknown(kind):
    return kind == TIP_SLIDE or kind == LINK2_ROLL or kind == LINK2_SLIDE


@njit(cache=True)
def evaluate(kind, q, y, p, ref, out):
    """Fill out (length NSOL) with the configuration and forces of state kind at travel y; False if undefined."""
    out[Q] = q
    out[RES] = 0.0
    if kind == TIP_STICK or kind == TIP_SLIDE:
        return _tip(kind, q, y, p, ref, out)
    if kind == LINK2_ROLL or kind == LINK2_SLIDE:
        return _link2(kind, q, y, p, ref, out)
    if kind == LINK1_SLIDE:
        return _link1(y, p, out)
    return False


@njit(cache=True)
def slip_rate(kind, sol, y, p, ref, work):
    """d(slip coordinate)/dy of a sliding state [l per l of travel]: the finger's material point over the object.

    Tip: r db/dy along t; link 2: r da2/dy - ds2/dy along the link (problem.md section 2: the
    sliding of the link's material point over the object). The unknown's rate
    comes from the implicit function theorem, dq/dy = -R_y / R_q.
    """
    q = sol[Q]
    e = 1e-7
    # one-sided differences, from whichever side the state is defined (near the knee only one is)
    if not evaluate(kind, q + e, y, p, ref, work):
        e = -e
        if not evaluate(kind, q + e, y, p, ref, work):
            return math.nan
    rq = (work[RES] - sol[RES]) / e
    if rq == 0.0:
        return math.nan
    e = 1e-7
    for _ in range(2):
        if evaluate(kind, q, y + e, p, ref, work):
            dq = -(work[RES] - sol[RES]) / rq
            if evaluate(kind, q + dq, y + e, p, ref, work):
                return (work[SLIPC] - sol[SLIPC]) / e
        e = -e
    return math.nan


@njit(cache=True)
def _friction_exit(kind, sol, y, p, ref, work):
    """A sticking state's force leaving the cone; a sliding state's slip reversing (or undefined)."""
    fn = sol[FN]
    if kind == TIP_STICK or kind == LINK2_ROLL:
        if y > ref[R_GRACE] and p[P_MU] * fn - abs(sol[FT]) < -GEOM_TOL * (1.0 + abs(fn)):
            return EV_CONE
    elif kind == TIP_SLIDE or kind == LINK2_SLIDE:
        rate = slip_rate(kind, sol, y, p, ref, work)
        if not math.isfinite(rate):
            return EV_NO_SOLUTION
        if ref[R_SIGMA] * rate > SLIP_TOL:
            return EV_SLIP
    return EV_NONE


@njit(cache=True)
def violation(kind, sol, y, p, ref, work):
    """The first violated event of state kind at a solved point (EV_NONE when the state holds)."""
    a1 = sol[A1]
    if a1 < -GEOM_TOL:
        return EV_A1_ZERO
    if a1 > math.pi + GEOM_TOL:
        return EV_A1_PI
    if second_gap(kind, sol, y, p) < -GEOM_TOL:
        return EV_SECOND
    sliding = kind == TIP_SLIDE or kind == LINK2_SLIDE or kind == LINK1_SLIDE
    if sliding and sol[FN] < -GEOM_TOL:
        return EV_FN
    if kind == TIP_STICK or kind == TIP_SLIDE:
        ev = _tip_exit(sol)
    elif kind == LINK2_ROLL or kind == LINK2_SLIDE:
        ev = _link2_exit(sol)
    elif kind == LINK1_SLIDE:
        ev = _link1_exit(sol)
    else:
        ev = EV_NONE
    if ev != EV_NONE:
        return ev
    return _friction_exit(kind, sol, y, p, ref, work)


@njit(cache=True)
def exit_state(kind, ev):
    """The state the path goes on in after event ev of state kind (at a cone exit, sliding: ref[R_SIGMA])."""
    if ev == EV_CONE:
        return TIP_SLIDE if kind == TIP_STICK else LINK2_SLIDE
    if ev == EV_SLIP:
        return TIP_STICK if kind == TIP_SLIDE else LINK2_ROLL
    if ev == EV_TIP_TO_LINK2:
        # the same contact point and force: a sliding contact goes on sliding the same way
        return LINK2_SLIDE if kind == TIP_SLIDE else LINK2_ROLL
    if ev == EV_LINK2_TO_TIP:
        return TIP_SLIDE if kind == LINK2_SLIDE else TIP_STICK
    if ev == EV_LINK1_KNEE:
        return LINK2_ROLL
    return LINK1_SLIDE  # EV_LINK2_KNEE: a straight finger's contact passes the knee onto link 1


@njit(cache=True)
def enter(kind, sol, y, p, ref, work):
    """Set the references of state kind entered at the solved point sol; its unknown's start value."""
    cx = p[P_XC]
    cy = p[P_YC0] - y
    gam = sol[A2] - sol[A1]
    ref[R_BRANCH] = 1.0 if gam >= 0.0 else -1.0
    if kind == TIP_STICK:
        tx = math.cos(sol[A1]) + math.cos(sol[A2])
        ty = math.sin(sol[A1]) + math.sin(sol[A2])
        d = math.hypot(tx - cx, ty - cy)
        ref[R_D0X] = p[P_R] * (tx - cx) / d
        ref[R_D0Y] = p[P_R] * (ty - cy) / d
        return 0.0
    if kind == TIP_SLIDE:
        tx = math.cos(sol[A1]) + math.cos(sol[A2])
        ty = math.sin(sol[A1]) + math.sin(sol[A2])
        return math.atan2(tx - cx, -(ty - cy))
    if kind == LINK2_ROLL:
        evaluate(LINK2_SLIDE, sol[A1], y, p, ref, work)
        ref[R_S0] = work[AUX]
        ref[R_A0] = work[A2]
        return sol[A1]
    if kind == LINK2_SLIDE:
        return sol[A1]
    return 0.0


@njit(cache=True)
def touch(site, param, y, p, ref, sol):
    """The state and references of a touch of the rest finger at site (parameter param) at travel y."""
    phi1 = p[P_PHI1]
    a2r = phi1 + p[P_PHI2]
    jx = math.cos(phi1)
    jy = math.sin(phi1)
    ref[R_BRANCH] = 1.0
    if site == SITE_LINK1:
        kind = LINK1_SLIDE
        px, py = param * jx, param * jy
    elif site == SITE_LINK2:
        kind = LINK2_ROLL
        px, py = jx + param * math.cos(a2r), jy + param * math.sin(a2r)
        ref[R_S0] = param
        ref[R_A0] = a2r
    else:
        kind = TIP_STICK
        px, py = jx + math.cos(a2r), jy + math.sin(a2r)
        ref[R_D0X] = px - p[P_XC]
        ref[R_D0Y] = py - (p[P_YC0] - y)
    sol[:] = 0.0
    sol[Q] = phi1
    sol[A1] = phi1
    sol[A2] = a2r
    sol[PX] = px
    sol[PY] = py
    return kind


@njit(cache=True)
def site_of_state(kind):
    """The contact site of a (one-contact) state."""
    if kind == LINK1_SLIDE:
        return SITE_LINK1
    return SITE_LINK2 if kind == LINK2_ROLL or kind == LINK2_SLIDE else SITE_TIP
