"""The compiled quasi-static push of one right finger (problem.md sections 2 and 4).

Everything here is scalar code compiled by numba (``cache=True``); the plain
reading of the same equations, in full residual form, is :mod:`.statics`, and
:mod:`.reference` steps a finger with it, slowly, to cross-check this kernel.

Each contact state reduces to at most one unknown, solved by Newton's method
from the previous step's value (never a jump: a step whose solution moves the
finger by more than ``dth_max`` is halved, and a path that cannot be continued
by ever smaller steps is ``jammed``):

- tip sticking: the tip stays on one material point of the object, so the
  configuration is the two-link inverse kinematics of a known point (no unknown);
- tip sliding: unknown ``b``, the contact angle around the object; the tip is
  ``C + r (sin b, -cos b)``, the configuration its inverse kinematics, and the
  torque balance must give ``f_t = sigma mu f_n``;
- link 2 rolling or sliding: unknown ``a1``; link 2 is the tangent from joint 2
  to the circle, ``f_n = -k2 th2 / s2`` (friction has no moment about joint 2),
  and either the rolling constraint ``s2 - s2_0 = r (a2 - a2_0)`` or the base
  torque balance with ``f_t = sigma mu f_n`` fixes ``a1``;
- link 1: ``th2 = 0`` (no moment about joint 2) and link 1 is the tangent from
  the base, in closed form; friction along link 1 passes through the base, so
  it never changes the equilibrium, and rolling would over-constrain the one
  degree of freedom left: the contact always slides.

Where no state continues the path (a loss of equilibrium: no solution, a slip
reversal that cannot stick, chatter), jam rule 'stop' ends the push jammed;
'snap' (problem.md section 2, item 4) lets the finger jump at that travel along the
frozen-travel flow (below, :func:`flow`) and goes on from where it comes to rest
(:func:`_after_loss`); the path then holds two steps at that travel, before
and after.

Units: lengths in link lengths, angles in radians, forces per unit k2
(``k1 = k_ratio``, ``k2 = 1``). Frames: the right finger's grasper frame, base at
the origin; the object's centre is ``(xc, yc0 - y)`` after travel y.

Sign conventions: ``n`` is the unit normal from the object's centre to the
contact (the direction of the normal force on the finger), ``t = rot90(n)``
(along a link, towards its far end), ``f_n = F . n``, ``f_t = F . t``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


# Contact states: the order of models.outcomes.ContactState.
FREE, TIP_STICK, TIP_SLIDE, LINK2_ROLL, LINK2_SLIDE, LINK1_ROLL, LINK1_SLIDE, ACTUATE, TWO_POINT = range(9)
# Endings: the order of models.results.Ending, then an internal error.
END_TWO_POINT, END_DEFLECTION_LIMIT, END_RELEASED, END_JAMMED, END_NO_CONTACT, END_ERROR = range(6)
# Contact sites: the order of models.outcomes.ContactSite.
SITE_LINK1, SITE_LINK2, SITE_TIP, SITE_NONE = range(4)

# Why a push ended (index into solver.MESSAGES).
(MSG_NONE, MSG_TWO_POINT, MSG_A1_ZERO, MSG_A1_PI, MSG_FACE, MSG_FACE_AT_CONTACT, MSG_FN_ZERO, MSG_PASSED,
 MSG_NO_CONTINUATION, MSG_CHATTER, MSG_NO_CONTACT, MSG_FACE_FIRST, MSG_STEP_LIMIT, MSG_ACTUATED,
 MSG_REVERSAL, MSG_SNAP_BLOCKED, MSG_SNAP_ENDLESS, MSG_SNAP_CYCLE, MSG_SNAP_CLEAR, MSG_SNAP_AT_REST,
 MSG_SNAP_LIMIT, MSG_SNAP_STRAIGHT, MSG_SNAP_KNEE) = range(23)

# Events, in priority order when two cross within one bisection interval.
(EV_NONE, EV_A1_ZERO, EV_A1_PI, EV_SECOND, EV_FN, EV_PASSED, EV_TIP_TO_LINK2, EV_LINK2_TO_TIP, EV_LINK2_KNEE,
 EV_LINK1_KNEE, EV_CONE, EV_SLIP, EV_NO_SOLUTION) = range(13)

# The push's summary record info (NINFO,): ending, first-contact site, yc0, number of final contacts, message,
# travel, state switches, steps tried, number of jumps.
I_ENDING, I_SITE, I_YC0, I_NCONTACTS, I_MESSAGE, I_TRAVEL, I_SWITCHES, I_TRIED, I_SNAPS = range(9)
NINFO = 9
# Parameter vector p.
P_PHI1, P_PHI2, P_KR, P_R, P_XC, P_MU, P_YC0 = range(7)
# State references: tip stick offset d0 = T - C, rolling start (s0, a0), friction sign, IK branch,
# and the travel up to which a stick entered at a slip reversal skips the cone test.
R_D0X, R_D0Y, R_S0, R_A0, R_SIGMA, R_BRANCH, R_GRACE = range(7)
# Solution record: q, th1, th2, a1, a2, fn, ft, aux (b or s), slip coordinate, px, py, residual.
Q, TH1, TH2, A1, A2, FN, FT, AUX, SLIPC, PX, PY, RES = range(12)
NSOL = 12

GEOM_TOL = 1e-12  # geometric event tolerance [l, rad]
SLIP_TOL = 1e-9  # a slip rate [l per l of travel] below this is no slip
Y_TOL = 1e-11  # event location in travel [l]
NEWTON_TOL = 1e-13  # residual, relative to 1 + f_n
H_MIN = 1e-10  # smallest travel increment before declaring no continuation [l]
PREDICTOR_RATIO = 0.25  # largest predictor error, as a fraction of the predicted change
CHATTER = 6  # state switches, each within CHATTER_TRAVEL of the last, before declaring jammed
CHATTER_TRAVEL = 1e-6  # [l]: a stick-slip cycle at a self-locking point advances by tolerances only
# At a slip reversal, sticking and sliding have the same velocity, so the sticking force only grazes
# the cone boundary: whether it enters the cone is decided at this travel beyond, above the noise.
REVERSAL_PROBE = 1e-5  # [l]
# A jump that cannot leave is told apart by where it is: the tip and link-2 states keep one knee branch
# (R_BRANCH, the knee bent outward), so their path ends where the knee straightens, the last located
# step within this of straight [rad]; a link-2 contact this close to the knee [l] needs f_n = -k2 th2 / s2,
# which grows without bound as the contact runs into the knee.
KNEE_STRAIGHT = 0.0035
KNEE_S = 1e-3


@njit(cache=True)
def wrap(a):
    """An angle in [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def tip_ik(tx, ty, branch):
    """Two-link inverse kinematics (unit links) of tip (tx, ty): ok, a1, a2; branch +1 bends the knee outward."""
    cg = 0.5 * (tx * tx + ty * ty) - 1.0
    if cg > 1.0 or cg < -1.0:
        return False, 0.0, 0.0
    gam = branch * math.acos(cg)
    a1 = math.atan2(ty, tx) - 0.5 * gam
    return True, a1, a1 + gam


@njit(cache=True)
def tip_force(a1, a2, th1, th2, kr, nx, ny):
    """Contact force at the tip from the torque balance: ok, f_n, f_t (normal n = (nx, ny)).

    k1 th1 = (T x F)_z and k2 th2 = ((T - J) x F)_z, a 2x2 system of
    determinant sin(a2 - a1); a straight finger carries only a zero load.
    """
    c2 = math.cos(a2)
    s2 = math.sin(a2)
    tx = math.cos(a1) + c2
    ty = math.sin(a1) + s2
    t1 = kr * th1
    det = tx * s2 - ty * c2
    if abs(det) < 1e-13:
        if abs(t1) + abs(th2) < 1e-13:
            return True, 0.0, 0.0
        return False, 0.0, 0.0
    fx = (t1 * c2 - tx * th2) / det
    fy = (s2 * t1 - ty * th2) / det
    return True, fx * nx + fy * ny, -fx * ny + fy * nx


@njit(cache=True)
def evaluate(kind, q, y, p, ref, out):
    """Fill out (length NSOL) with the configuration and forces of state kind at travel y; False if undefined."""
    phi1 = p[P_PHI1]
    phi2 = p[P_PHI2]
    kr = p[P_KR]
    r = p[P_R]
    mu = p[P_MU]
    cx = p[P_XC]
    cy = p[P_YC0] - y
    out[Q] = q
    out[RES] = 0.0
    if kind == TIP_STICK or kind == TIP_SLIDE:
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
        th1 = wrap(a1 - phi1)
        a1 = phi1 + th1
        a2 = a1 + gam
        th2 = gam - phi2
        nx = (tx - cx) / r
        ny = (ty - cy) / r
        ok, fn, ft = tip_force(a1, a2, th1, th2, kr, nx, ny)
        if not ok:
            return False
        b = math.atan2(nx, -ny)
        out[AUX] = b
        if kind == TIP_SLIDE:
            out[RES] = ft - ref[R_SIGMA] * mu * fn
            out[SLIPC] = r * b
        else:
            out[SLIPC] = 0.0
        out[PX] = tx
        out[PY] = ty
    elif kind == LINK2_ROLL or kind == LINK2_SLIDE:
        a1 = q
        th1 = a1 - phi1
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
        th2 = gam - phi2
        s = math.sqrt(d2 - r * r)
        fn = -th2 / s
        sg = math.sin(gam)
        cg = math.cos(gam)
        if kind == LINK2_ROLL:
            out[RES] = s - ref[R_S0] - r * (a2 - ref[R_A0])
            # k1 th1 = -fn (cos(gam) + s) + ft sin(gam): a straight finger's friction has no moment either
            ft = (kr * th1 + fn * (cg + s)) / sg if abs(sg) > 1e-12 else math.inf
        else:
            ft = ref[R_SIGMA] * mu * fn
            out[RES] = kr * th1 + fn * (cg + s) - ft * sg
        out[AUX] = s
        out[SLIPC] = r * a2 - s
        out[PX] = jx + s * math.cos(a2)
        out[PY] = jy + s * math.sin(a2)
    elif kind == LINK1_SLIDE:
        r2 = cx * cx + cy * cy
        if r2 <= r * r * (1.0 + 1e-12):
            return False
        rr = math.sqrt(r2)
        th1 = wrap(math.atan2(cy, cx) - math.asin(r / rr) - phi1)
        a1 = phi1 + th1
        th2 = 0.0
        a2 = a1 + phi2
        s = math.sqrt(r2 - r * r)
        fn = -kr * th1 / s
        # slip of link 1's material point over the object, d(r a1 - s)/dy, in closed form
        rate = r * (-cx / r2 - r * cy / (r2 * s)) + cy / s
        ft = 0.0 if rate == 0.0 else -math.copysign(mu * fn, rate)
        out[AUX] = s
        out[SLIPC] = r * a1 - s
        out[PX] = s * math.cos(a1)
        out[PY] = s * math.sin(a1)
    else:
        return False
    out[TH1] = th1
    out[TH2] = th2
    out[A1] = a1
    out[A2] = a2
    out[FN] = fn
    out[FT] = ft
    return True


@njit(cache=True)
def has_unknown(kind):
    return kind == TIP_SLIDE or kind == LINK2_ROLL or kind == LINK2_SLIDE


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
def reach(kind, sol, y0, y1, slope, p, ref, out, work, dth_max):
    """Continue the solution sol at y0 to y1 in up to 16 even substeps, each started at q + slope dy.

    A far Newton start can fail, and near the knee the state is defined only in
    a thin band around the solution, so the start follows the known slope dq/dy.
    """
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
def seg_closest(ax, ay, bx, by, cx, cy):
    """Distance from (cx, cy) to segment a-b, the parameter t in [0, 1] and the closest point."""
    ex = bx - ax
    ey = by - ay
    t = ((cx - ax) * ex + (cy - ay) * ey) / (ex * ex + ey * ey)
    t = min(1.0, max(0.0, t))
    qx = ax + t * ex
    qy = ay + t * ey
    return math.hypot(cx - qx, cy - qy), t, qx, qy


@njit(cache=True)
def second_gap(kind, sol, y, p):
    """Distance from the object to the link not in contact, minus r [l] (negative: a second contact)."""
    cx = p[P_XC]
    cy = p[P_YC0] - y
    jx = math.cos(sol[A1])
    jy = math.sin(sol[A1])
    if kind == LINK1_SLIDE:
        d, _, _, _ = seg_closest(jx, jy, jx + math.cos(sol[A2]), jy + math.sin(sol[A2]), cx, cy)
    else:
        d, _, _, _ = seg_closest(0.0, 0.0, jx, jy, cx, cy)
    return d - p[P_R]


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
    fn = sol[FN]
    sliding = kind == TIP_SLIDE or kind == LINK2_SLIDE or kind == LINK1_SLIDE
    if sliding and fn < -GEOM_TOL:
        return EV_FN
    if kind == TIP_STICK or kind == TIP_SLIDE:
        b = sol[AUX]
        if b < -0.5 * math.pi - GEOM_TOL or b < sol[A2] - math.pi - GEOM_TOL:
            return EV_PASSED
        if b > sol[A2] + GEOM_TOL:
            return EV_TIP_TO_LINK2
    elif kind == LINK2_ROLL or kind == LINK2_SLIDE:
        if sol[AUX] > 1.0 + GEOM_TOL:
            return EV_LINK2_TO_TIP
        if sol[AUX] < 1e-9:
            return EV_LINK2_KNEE
    elif kind == LINK1_SLIDE:
        if sol[AUX] > 1.0 + GEOM_TOL:
            return EV_LINK1_KNEE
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
def first_contact(phi1, phi2, r, xc):
    """Where the circle descending along x = xc first meets the rest finger: site, yc0, parameter.

    Each segment's first touch is its tangent point on the upper side (when the
    foot lies on the segment) or an end point; the highest over the segments
    wins. The parameter is s along the link, or the tip's contact angle b.
    """
    a2 = phi1 + phi2
    jx = math.cos(phi1)
    jy = math.sin(phi1)
    tx = jx + math.cos(a2)
    ty = jy + math.sin(a2)
    best = -math.inf
    site = SITE_NONE
    param = 0.0
    c1 = math.cos(phi1)
    if c1 > 1e-12:
        s = (xc + r * math.sin(phi1)) / c1
        if 0.0 <= s <= 1.0:
            best = s * jy + r * c1
            site = SITE_LINK1
            param = s
    c2 = math.cos(a2)
    if c2 > 1e-12:
        s = (xc - jx + r * math.sin(a2)) / c2
        if 0.0 <= s <= 1.0:
            yc = jy + s * math.sin(a2) + r * c2
            if yc > best:
                best = yc
                site = SITE_LINK2
                param = s
    if abs(xc - tx) <= r:
        yc = ty + math.sqrt(r * r - (xc - tx) ** 2)
        if yc > best:
            best = yc
            site = SITE_TIP
            param = math.asin((tx - xc) / r)
    # the knee and the base are end points too; neither is ever first for phi2 >= 0 except at ties
    for ex, ey, es in ((jx, jy, SITE_LINK1), (0.0, 0.0, SITE_NONE)):
        if abs(xc - ex) <= r:
            yc = ey + math.sqrt(r * r - (xc - ex) ** 2)
            if yc > best + 1e-12:
                best = yc
                site = es
                param = 1.0
    return site, best, param


@njit(cache=True)
def _record(n, y, kind, sol, ys, th1s, th2s, states, pxs, pys, fns, fts):
    ys[n] = y
    th1s[n] = sol[TH1]
    th2s[n] = sol[TH2]
    states[n] = kind
    pxs[n] = sol[PX]
    pys[n] = sol[PY]
    fns[n] = sol[FN]
    fts[n] = sol[FT]
    return n + 1


@njit(cache=True)
def _enter(kind, sol, y, p, ref, work):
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
def push(phi1, phi2, kr, r, xc, mu, actuate, snap, h_max, dth_max,
         ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, snaps, info):
    """One right finger's push; fills the path arrays and returns the number of recorded steps.

    phi1, phi2 [rad], kr = k1/k2, r and xc [l], mu [-], actuate: link-1 policy
    'actuate' when True; snap: jam rule 'snap' when True (a loss of equilibrium
    jumps, :func:`_jump`), else 'stop' (it ends the push jammed); h_max: largest
    travel increment [l]; dth_max: largest change of th1 or th2 in one step
    [rad]. Path arrays of shape (nmax,); a jump records its configurations
    before and after as two steps at the same travel. contacts (2, 4): site, x,
    y, beta [rad] of the final contacts; snaps (smax, 6): travel [l], th1, th2
    before, th1, th2 after [rad], landed state of each jump; info (9,): ending,
    first-contact site, yc0, number of contacts, message, travel, number of
    state switches, steps tried, number of jumps.
    """
    nmax = ys.shape[0]
    p = np.empty(7)
    p[P_PHI1] = phi1
    p[P_PHI2] = phi2
    p[P_KR] = kr
    p[P_R] = r
    p[P_XC] = xc
    p[P_MU] = mu
    ref = np.zeros(7)
    ref[R_BRANCH] = 1.0
    ref[R_GRACE] = -1.0
    sol = np.zeros(NSOL)
    trial = np.zeros(NSOL)
    mid = np.zeros(NSOL)
    work = np.zeros(NSOL)
    jout = np.zeros(NJ)
    trace = np.zeros((0, 3))
    book = np.zeros(3)  # jumps so far, travel of the last, jumps in a row each within CHATTER_TRAVEL
    book[1] = -1.0
    info[:] = 0.0
    contacts[:, :] = 0.0
    site, yc0, param = first_contact(phi1, phi2, r, xc)
    info[I_SITE] = site
    info[I_YC0] = yc0
    if site == SITE_NONE or yc0 < r - GEOM_TOL:
        info[I_ENDING] = END_NO_CONTACT
        info[I_SITE] = SITE_NONE
        info[I_YC0] = math.nan
        info[I_MESSAGE] = MSG_FACE_FIRST if site != SITE_NONE else MSG_NO_CONTACT
        return 0
    p[P_YC0] = yc0
    kind = _touch(site, param, 0.0, p, ref, sol)
    px, py = sol[PX], sol[PY]
    n = _record(0, 0.0, kind, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
    contacts[0, 0] = site
    contacts[0, 1] = px
    contacts[0, 2] = py
    contacts[0, 3] = math.atan2(px - xc, -(py - yc0))
    info[I_NCONTACTS] = 1
    if yc0 - r <= GEOM_TOL:  # only link 1 lying on the face (phi1 = 0) is touched: nothing deflects
        info[I_ENDING] = END_NO_CONTACT
        info[I_MESSAGE] = MSG_FACE_AT_CONTACT
        return n
    if site == SITE_LINK1 and actuate:
        return _actuate(p, param, ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info, n)
    if not evaluate(kind, sol[Q], 0.0, p, ref, sol):
        info[I_ENDING] = END_ERROR
        return n
    y = 0.0
    y_face = yc0 - r
    h = 1e-8  # grown fast: a straight finger's deflection goes as sqrt(travel) at first
    q_prev = sol[Q]
    th1_prev = 0.0
    th2_prev = 0.0
    y_prev = -1.0
    last_switch = -1.0
    chatter = 0
    switches = 0
    tried = 0
    while True:
        if n >= nmax - 2 or tried > 20 * nmax:
            info[I_ENDING] = END_ERROR
            info[I_MESSAGE] = MSG_STEP_LIMIT
            break
        y_new = min(y + h, y_face)
        guess = sol[Q]
        predicted = y_prev >= 0.0 and has_unknown(kind) and states[n - 1] == kind
        if predicted:
            w = (y_new - y) / (y - y_prev)
            guess = sol[Q] + (sol[Q] - q_prev) * w
        tried += 1
        ok = solve(kind, guess, y_new, p, ref, trial, work)
        if ok:
            ok = abs(trial[TH1] - sol[TH1]) <= dth_max and abs(trial[TH2] - sol[TH2]) <= dth_max
            # another branch can pass within dth_max: on one smooth branch the linear predictor's
            # error is second order, small against the step's own change
            if ok and predicted:
                for now, before, new in ((sol[TH1], th1_prev, trial[TH1]), (sol[TH2], th2_prev, trial[TH2])):
                    change = (now - before) * w
                    ok = ok and abs(new - now - change) <= PREDICTOR_RATIO * abs(change) + 1e-9
        if not ok:
            if y_new - y > H_MIN:
                h = 0.5 * (y_new - y)
                continue
            ev = EV_NO_SOLUTION
        else:
            ev = violation(kind, trial, y_new, p, ref, work)
        if ev == EV_NONE:
            q_prev = sol[Q]
            th1_prev = sol[TH1]
            th2_prev = sol[TH2]
            y_prev = y
            sol[:] = trial
            y = y_new
            n = _record(n, y, kind, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
            if y >= y_face:
                info[I_ENDING] = END_DEFLECTION_LIMIT
                info[I_MESSAGE] = MSG_FACE
                break
            h = min((4.0 if h < 0.01 * h_max else 1.6) * h, h_max)
            continue
        # locate the event: the largest travel at which the state still holds
        lo = y
        hi = y_new
        slope = (trial[Q] - sol[Q]) / (y_new - y) if ok and has_unknown(kind) else 0.0
        while hi - lo > Y_TOL:
            ym = 0.5 * (lo + hi)
            if reach(kind, sol, lo, ym, slope, p, ref, mid, work, dth_max):
                e = violation(kind, mid, ym, p, ref, work)
                if e == EV_NONE:
                    lo = ym
                    sol[:] = mid
                    continue
                ev = e
            # where the state cannot be reached, the event already seen beyond stands
            hi = ym
        if lo > y:
            y_prev = -1.0
            y = lo
            n = _record(n, y, kind, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
        # what happens there
        if ev != EV_SECOND and ev != EV_A1_ZERO and y_face - y <= 1e-9:
            # anything else within rounding of the face is the object reaching it (and at xc = 0 on
            # link 1 the tangent from the base degenerates there)
            info[I_ENDING] = END_DEFLECTION_LIMIT
            info[I_MESSAGE] = MSG_FACE
            break
        if ev == EV_A1_ZERO or ev == EV_A1_PI:
            info[I_ENDING] = END_DEFLECTION_LIMIT
            info[I_MESSAGE] = MSG_A1_ZERO if ev == EV_A1_ZERO else MSG_A1_PI
            break
        if ev == EV_SECOND:
            _two_point(kind, sol, y, p, contacts, info)
            states[n - 1] = TWO_POINT
            info[I_ENDING] = END_TWO_POINT
            info[I_MESSAGE] = MSG_TWO_POINT
            break
        if ev == EV_FN or ev == EV_PASSED:
            info[I_ENDING] = END_RELEASED
            info[I_MESSAGE] = MSG_FN_ZERO if ev == EV_FN else MSG_PASSED
            break
        if ev == EV_NO_SOLUTION:
            go_on, n, kind, y = _lost(snap, MSG_NO_CONTINUATION, kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps,
                                       book, ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info)
            if go_on:
                y_prev = -1.0
                h = 1e-8
                continue
            break
        if ev == EV_CONE:
            # leave the cone on the side the force is heading: the one sliding direction through this point
            solve(kind, sol[Q], hi, p, ref, mid, work)
            new = TIP_SLIDE if kind == TIP_STICK else LINK2_SLIDE
            ref[R_SIGMA] = 1.0 if mid[FT] >= 0.0 else -1.0
        elif ev == EV_SLIP:
            new = TIP_STICK if kind == TIP_SLIDE else LINK2_ROLL
        elif ev == EV_TIP_TO_LINK2:
            # the same contact point and force: a sliding contact goes on sliding the same way
            new = LINK2_SLIDE if kind == TIP_SLIDE else LINK2_ROLL
        elif ev == EV_LINK2_TO_TIP:
            new = TIP_SLIDE if kind == LINK2_SLIDE else TIP_STICK
        elif ev == EV_LINK1_KNEE:
            new = LINK2_ROLL
        else:  # EV_LINK2_KNEE: a straight finger's contact passes the knee onto link 1
            new = LINK1_SLIDE
        if y - last_switch < CHATTER_TRAVEL:
            chatter += 1
        else:
            chatter = 0
        last_switch = y
        switches += 1
        if chatter >= CHATTER:
            go_on, n, kind, y = _lost(snap, MSG_CHATTER, kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps,
                                       book, ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info)
            if go_on:
                y_prev = -1.0
                h = 1e-8
                continue
            break
        q0 = _enter(new, sol, y, p, ref, work)
        if not solve(new, q0, y, p, ref, trial, work):
            go_on, n, kind, y = _lost(snap, MSG_NO_CONTINUATION, kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps,
                                       book, ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info)
            if go_on:
                y_prev = -1.0
                h = 1e-8
                continue
            break
        if ev == EV_SLIP:
            # decide the graze: the stick must be inside the cone a little further on
            if not reach(new, trial, y, y + REVERSAL_PROBE, 0.0, p, ref, mid, work, dth_max) or \
                    p[P_MU] * mid[FN] - abs(mid[FT]) < 0.0:
                go_on, n, kind, y = _lost(snap, MSG_REVERSAL, kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps,
                                           book, ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info)
                if go_on:
                    y_prev = -1.0
                    h = 1e-8
                    continue
                break
            ref[R_GRACE] = y + REVERSAL_PROBE
        kind = new
        sol[:] = trial
        n = _record(n, y, kind, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
        h = 1e-8
    if info[I_ENDING] != END_TWO_POINT and info[I_ENDING] != END_ERROR and kind != FREE:
        contacts[0, 0] = SITE_LINK1 if kind == LINK1_SLIDE else (SITE_LINK2 if kind == LINK2_ROLL or kind == LINK2_SLIDE else SITE_TIP)
        contacts[0, 1] = sol[PX]
        contacts[0, 2] = sol[PY]
        contacts[0, 3] = math.atan2(sol[PX] - xc, -(sol[PY] - (yc0 - y)))
        info[I_NCONTACTS] = 1
    info[I_TRAVEL] = y
    info[I_SWITCHES] = switches
    info[I_TRIED] = tried
    info[I_SNAPS] = book[0]
    return n


@njit(cache=True)
def _lost(snap, stop_message, kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps, book,
          ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info):
    """Equilibrium lost in state kind at travel y: under jam_rule 'snap' the finger jumps (:func:`_after_loss`),
    under 'stop' the push ends jammed with stop_message. Returns (go_on, n, kind, y) as _after_loss does."""
    if snap:
        return _after_loss(kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps, book,
                           ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info)
    info[I_ENDING] = END_JAMMED
    info[I_MESSAGE] = stop_message
    return False, n, kind, y


@njit(cache=True)
def _after_loss(kind, sol, y, n, p, ref, trial, mid, work, jout, trace, snaps, book,
                ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info):
    """Jump where the equilibrium of state kind (solution sol at travel y) is lost; record it.

    Records the jump in snaps and its configuration after (two path steps at
    the one travel: the one before is already recorded). Returns (go_on, n,
    kind, y): go_on where the push goes on from sol, in state kind at travel y
    (the landed state, or the next touch after springing back to rest);
    otherwise info holds the ending. book (3,): jumps so far, the travel of
    the last, and how many in a row each came within CHATTER_TRAVEL of the last.
    """
    nsnap = int(book[0])
    if nsnap >= snaps.shape[0]:
        info[I_ENDING] = END_JAMMED
        info[I_MESSAGE] = MSG_SNAP_LIMIT
        return False, n, kind, y
    book[2] = book[2] + 1.0 if y - book[1] < CHATTER_TRAVEL else 0.0
    book[1] = y
    if book[2] >= CHATTER:
        info[I_ENDING] = END_JAMMED
        info[I_MESSAGE] = MSG_SNAP_CYCLE
        return False, n, kind, y
    ending, message, landed, kind_on, y_on = _jump(kind, sol, y, p, ref, trial, work, jout, trace)
    if ending == END_JAMMED:
        info[I_ENDING] = END_JAMMED
        info[I_MESSAGE] = message
        return False, n, kind, y
    snaps[nsnap, 0] = y
    snaps[nsnap, 1] = sol[TH1]
    snaps[nsnap, 2] = sol[TH2]
    snaps[nsnap, 3] = 0.0 if landed == FREE else trial[TH1]
    snaps[nsnap, 4] = 0.0 if landed == FREE else trial[TH2]
    snaps[nsnap, 5] = TWO_POINT if ending == END_TWO_POINT else landed
    book[0] = nsnap + 1
    if landed == FREE:
        # at rest clear of the object: the rest pose at this travel, then the next touch (if any)
        mid[:] = 0.0
        mid[PX] = math.nan
        mid[PY] = math.nan
        n = _record(n, y, FREE, mid, ys, th1s, th2s, states, pxs, pys, fns, fts)
        if ending >= 0:
            sol[:] = mid
            info[I_ENDING] = ending
            info[I_MESSAGE] = message
            return False, n, FREE, y
        sol[:] = trial
        n = _record(n, y_on, kind_on, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
        return True, n, kind_on, y_on
    sol[:] = trial
    if ending == END_TWO_POINT:
        _two_point(landed, sol, y, p, contacts, info)
        n = _record(n, y, TWO_POINT, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
        info[I_ENDING] = END_TWO_POINT
        info[I_MESSAGE] = MSG_TWO_POINT
        return False, n, landed, y
    n = _record(n, y, landed, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
    if ending >= 0:
        info[I_ENDING] = ending
        info[I_MESSAGE] = message
        return False, n, landed, y
    return True, n, landed, y


@njit(cache=True)
def _pose(seg, th1, th2, fn, ft, y, p, out):
    """Fill out with the configuration (th1, th2) [rad] and its contact on segment seg (0: none, NaN point)."""
    out[:] = 0.0
    a1 = p[P_PHI1] + th1
    a2 = a1 + p[P_PHI2] + th2
    out[Q] = a1
    out[TH1] = th1
    out[TH2] = th2
    out[A1] = a1
    out[A2] = a2
    out[FN] = fn
    out[FT] = ft
    if seg == 0:
        out[PX] = math.nan
        out[PY] = math.nan
        return
    jx = math.cos(a1)
    jy = math.sin(a1)
    if seg == 1:
        _, _, qx, qy = seg_closest(0.0, 0.0, jx, jy, p[P_XC], p[P_YC0] - y)
    else:
        _, _, qx, qy = seg_closest(jx, jy, jx + math.cos(a2), jy + math.sin(a2), p[P_XC], p[P_YC0] - y)
    out[PX] = qx
    out[PY] = qy


@njit(cache=True)
def _jump(kind, sol, y, p, ref, trial, work, jout, trace):
    """The jump at travel y from the lost equilibrium sol of state kind (problem.md section 2, item 4, 'snap').

    Runs the frozen-travel flow of :func:`.flow` and fills trial with the
    configuration where the finger comes to rest, solved in the state it landed
    in. Returns (ending, message, landed, kind_on, y_on): ending -1 where the
    push goes on, in state kind_on from travel y_on (after landing: the landed
    state at y; after springing back to the rest pose: the state of the next
    touch of the approaching object, trial then holding it); otherwise the
    ending and message that end the push there (END_JAMMED: the jump cannot
    leave, trial unset).
    """
    cy = p[P_YC0] - y
    if abs(sol[TH1]) + abs(sol[TH2]) < 1e-12:
        # at the rest pose the springs hold no energy: there is nothing to relax
        return END_JAMMED, MSG_SNAP_AT_REST, kind, kind, y
    seg0 = 1 if kind == LINK1_SLIDE else 2
    code = flow(p[P_PHI1], p[P_PHI2], p[P_KR], p[P_R], p[P_MU], p[P_XC], cy, sol[TH1], sol[TH2], seg0,
                     trace, jout)
    if code == JUMP_BLOCKED:
        if abs(sol[A2] - sol[A1]) < KNEE_STRAIGHT:
            return END_JAMMED, MSG_SNAP_STRAIGHT, kind, kind, y
        if (kind == LINK2_ROLL or kind == LINK2_SLIDE) and sol[AUX] < KNEE_S:
            return END_JAMMED, MSG_SNAP_KNEE, kind, kind, y
        return END_JAMMED, MSG_SNAP_BLOCKED, kind, kind, y
    if code == JUMP_ENDLESS:
        return END_JAMMED, MSG_SNAP_ENDLESS, kind, kind, y
    seg = int(jout[J_SEG])
    _pose(seg, jout[J_TH1], jout[J_TH2], jout[J_FN], jout[J_FT], y, p, trial)
    on_tip = seg == 2 and jout[J_T] >= 1.0 - 1e-12
    if code == JUMP_REST_FREE:
        # the rest finger touching the object already is touched now; else the next touch as it approaches
        g1, t1 = gap(1, 0.0, 0.0, p[P_PHI1], p[P_PHI2], p[P_R], p[P_XC], cy)
        g2, t2 = gap(2, 0.0, 0.0, p[P_PHI1], p[P_PHI2], p[P_R], p[P_XC], cy)
        if min(g1, g2) <= LIFT_GAP:
            yc = cy
            if g2 <= g1:
                site = SITE_TIP if t2 >= 1.0 - 1e-12 else SITE_LINK2
                param = t2
            else:
                site = SITE_LINK1
                param = t1
        else:
            site, yc, param = next_touch(p[P_PHI1], p[P_PHI2], p[P_R], p[P_XC], cy)
        if site == SITE_NONE:
            return END_RELEASED, MSG_SNAP_CLEAR, FREE, FREE, y
        y_on = p[P_YC0] - yc
        if yc - p[P_R] <= GEOM_TOL:
            return END_DEFLECTION_LIMIT, MSG_FACE, FREE, FREE, y
        kind_on = _touch(site, param, y_on, p, ref, trial)
        if not evaluate(kind_on, trial[Q], y_on, p, ref, trial):
            return END_JAMMED, MSG_NO_CONTINUATION, FREE, FREE, y
        return -1, MSG_NONE, FREE, kind_on, y_on
    if seg == 1:
        sliding = LINK1_SLIDE
    elif on_tip:
        sliding = TIP_SLIDE
    else:
        sliding = LINK2_SLIDE
    if seg == 2 and not on_tip:
        # the kernel's link-2 states hold the object on link 2's inner side (counter-clockwise from the
        # link); on the outer side the tip has passed around the object during the jump
        ux = math.cos(trial[A2])
        uy = math.sin(trial[A2])
        if ux * (cy - math.sin(trial[A1])) - uy * (p[P_XC] - math.cos(trial[A1])) < 0.0:
            return END_RELEASED, MSG_PASSED, sliding, sliding, y
    if code == JUMP_TWO_POINT:
        return END_TWO_POINT, MSG_TWO_POINT, sliding, sliding, y
    if code == JUMP_A1_ZERO:
        return END_DEFLECTION_LIMIT, MSG_A1_ZERO, sliding, sliding, y
    if code == JUMP_A1_PI:
        return END_DEFLECTION_LIMIT, MSG_A1_PI, sliding, sliding, y
    # at rest in contact: the sticking state of that site (link 1's contact is its one state)
    landed = LINK1_SLIDE if seg == 1 else (TIP_STICK if on_tip else LINK2_ROLL)
    th1 = trial[TH1]
    th2 = trial[TH2]
    q0 = _enter(landed, trial, y, p, ref, work)
    # the landed state, solved at this travel, must be the configuration the flow came to rest in
    if not solve(landed, q0, y, p, ref, trial, work) or abs(trial[TH1] - th1) + abs(trial[TH2] - th2) > 1e-6:
        return END_JAMMED, MSG_NO_CONTINUATION, landed, landed, y
    if landed == kind and abs(trial[TH1] - sol[TH1]) + abs(trial[TH2] - sol[TH2]) < 1e-9:
        return END_JAMMED, MSG_SNAP_BLOCKED, kind, kind, y
    return -1, MSG_NONE, landed, landed, y


@njit(cache=True)
def _touch(site, param, y, p, ref, sol):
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
def _two_point(kind, sol, y, p, contacts, info):
    """The two contacts of a two-point contact: the one in progress, then the other link's."""
    cx = p[P_XC]
    cy = p[P_YC0] - y
    jx = math.cos(sol[A1])
    jy = math.sin(sol[A1])
    contacts[0, 0] = SITE_LINK1 if kind == LINK1_SLIDE else (SITE_TIP if kind == TIP_STICK or kind == TIP_SLIDE else SITE_LINK2)
    contacts[0, 1] = sol[PX]
    contacts[0, 2] = sol[PY]
    contacts[0, 3] = math.atan2(sol[PX] - cx, -(sol[PY] - cy))
    if kind == LINK1_SLIDE:
        _, t, qx, qy = seg_closest(jx, jy, jx + math.cos(sol[A2]), jy + math.sin(sol[A2]), cx, cy)
        contacts[1, 0] = SITE_TIP if t >= 1.0 - 1e-9 else SITE_LINK2
    else:
        _, t, qx, qy = seg_closest(0.0, 0.0, jx, jy, cx, cy)
        contacts[1, 0] = SITE_LINK1
    contacts[1, 1] = qx
    contacts[1, 2] = qy
    contacts[1, 3] = math.atan2(qx - cx, -(qy - cy))
    info[I_NCONTACTS] = 2


@njit(cache=True)
def _actuate(p, s1, ys, th1s, th2s, states, pxs, pys, fns, fts, contacts, info, n):
    """Link-1 policy 'actuate': the robot stops at first contact, joint 2 turns inward until link 2 touches.

    Seen from joint 2 the object's centre is at distance D and angle delta;
    the turning link meets the circle first along its length when the tangent
    from joint 2 (angle delta - asin(r/D), foot sqrt(D^2 - r^2)) falls on it,
    else with its tip (|J + u(a) - C| = r, the law of cosines).
    """
    phi1 = p[P_PHI1]
    phi2 = p[P_PHI2]
    r = p[P_R]
    cx = p[P_XC]
    cy = p[P_YC0]
    jx = math.cos(phi1)
    jy = math.sin(phi1)
    dx = cx - jx
    dy = cy - jy
    d = math.hypot(dx, dy)
    delta = math.atan2(dy, dx)
    foot = math.sqrt(max(0.0, d * d - r * r))
    if foot <= 1.0:
        a = delta - math.asin(r / d)
        qx = jx + foot * math.cos(a)
        qy = jy + foot * math.sin(a)
        contacts[1, 0] = SITE_LINK2
    else:
        a = delta - math.acos((1.0 + d * d - r * r) / (2.0 * d))
        qx = jx + math.cos(a)
        qy = jy + math.sin(a)
        contacts[1, 0] = SITE_TIP
    a = phi1 + phi2 + wrap(a - phi1 - phi2)
    contacts[0, 0] = SITE_LINK1
    contacts[0, 1] = s1 * jx
    contacts[0, 2] = s1 * jy
    contacts[0, 3] = math.atan2(s1 * jx - cx, -(s1 * jy - cy))
    contacts[1, 1] = qx
    contacts[1, 2] = qy
    contacts[1, 3] = math.atan2(qx - cx, -(qy - cy))
    steps = 8
    sol = np.zeros(NSOL)
    sol[PX] = s1 * jx
    sol[PY] = s1 * jy
    for i in range(1, steps + 1):
        sol[TH2] = (a - phi1 - phi2) * i / steps
        n = _record(n, 0.0, ACTUATE, sol, ys, th1s, th2s, states, pxs, pys, fns, fts)
    states[n - 1] = TWO_POINT
    info[I_ENDING] = END_TWO_POINT
    info[I_NCONTACTS] = 2
    info[I_MESSAGE] = MSG_ACTUATED
    return n


# --- The jump (jam_rule 'snap'): the frozen-travel flow of a finger whose equilibrium branch ended. ---
#
# The jump of a finger whose equilibrium branch ended (problem.md section 2, item 4, ``jam_rule=snap``).
#
# At frozen travel the finger follows the vanishing-viscosity limit of its joint
# dynamics ``C thdot = -K th + J^T f`` with ``C = tau K`` (the engine's joint
# damping proportional to stiffness). tau only scales time, so the flow is a
# path in joint space, computed here with tau = 1:
#
# - free: ``thdot = -th``, the straight line ``th(s) = s th0`` towards the rest
#   pose (s from 1 to 0), until a link or the tip touches the object;
# - one contact, active while the free flow would enter the object: the
#   contact's normal velocity is zero, so the finger moves along the contact
#   manifold ``g(th) = 0`` (g: distance from the object's centre to the touching
#   link's segment, minus r), ``thdot = lam v`` with v the unit tangent of the
#   manifold; ``lam`` and ``f_n >= 0`` follow from the two joint equations with
#   the friction ``f_t = -mu f_n sign(slip)`` opposing the slip of the finger's
#   material point. At a point contact with the object at rest, sticking means
#   no motion at all, so a contact sticks exactly where the finger comes to
#   rest: where ``lam`` falls to zero the force lies on the cone's boundary and
#   balances the springs.
#
# The flow ends at rest (the rest pose, or a contact at rest), at a second
# contact (two-point contact), at the deflection limit, or blocked: no
# admissible motion leaves the configuration (the free flow enters the object,
# and neither sliding direction is consistent with ``f_n >= 0`` and friction
# opposing the slip).
#
# Everything is scalar code compiled by numba, self-contained (the kernel
# imports this module). Units and frame as in :mod:`.kernel`: lengths in link
# lengths, angles in radians, forces per unit k2 (``k1 = kr``, ``k2 = 1``), the
# right finger's grasper frame with the object's centre at ``(cx, cy)``.
# Segment 1 is link 1 (base to joint 2), segment 2 is link 2 (joint 2 to the tip).
#
# It lives in this file because numba's on-disk cache checks only the source file of the function it caches:
# a kernel calling compiled code in another file would keep the old callee after that file is edited.
# How a jump ends (out[J_CODE]).
JUMP_REST_FREE, JUMP_LANDED, JUMP_TWO_POINT, JUMP_A1_ZERO, JUMP_A1_PI, JUMP_BLOCKED, JUMP_ENDLESS = range(7)
# Flow modes, as recorded in the trace: free, or in contact on segment 1 or 2.
MODE_FREE, MODE_SEG1, MODE_SEG2 = range(3)
# Output vector: code, th1, th2, contact segment (0 none), parameter t along it, f_n, f_t, trace length.
J_CODE, J_TH1, J_TH2, J_SEG, J_T, J_FN, J_FT, J_NTRACE = range(8)
NJ = 8

GAP_TOL = 1e-12  # a gap below -GAP_TOL enters the object [l]
# a segment that has just lifted off (its normal velocity zero to first order) touches again only
# where it enters the object by this much, until it has cleared the object by as much [l]
LIFT_GAP = 1e-9
DEPART = 1e-5  # the probe displacement along the contact manifold that decides the departure [rad]
STEP = 2e-3  # largest change of th1 or th2 per flow step [rad]
BISECT_TOL = 1e-14  # event location along a flow step, as a fraction of the step
MAX_STEPS = 200000  # flow steps before a jump is declared endless
MAX_MODES = 200  # mode changes (lift-off, touch, segment change) before a jump is declared endless


@njit(cache=True)
def _segment(seg, th1, th2, phi1, phi2):
    """Segment seg's end points (ax, ay, bx, by) and joint 2 (jx, jy) [l]."""
    a1 = phi1 + th1
    a2 = a1 + phi2 + th2
    jx = math.cos(a1)
    jy = math.sin(a1)
    if seg == 1:
        return 0.0, 0.0, jx, jy, jx, jy
    return jx, jy, jx + math.cos(a2), jy + math.sin(a2), jx, jy


@njit(cache=True)
def gap(seg, th1, th2, phi1, phi2, r, cx, cy):
    """Distance from the object's centre to segment seg, minus r [l], and the closest point's parameter t."""
    ax, ay, bx, by, _, _ = _segment(seg, th1, th2, phi1, phi2)
    ex = bx - ax
    ey = by - ay
    t = ((cx - ax) * ex + (cy - ay) * ey) / (ex * ex + ey * ey)
    t = min(1.0, max(0.0, t))
    return math.hypot(cx - ax - t * ex, cy - ay - t * ey) - r, t


@njit(cache=True)
def contact_jacobian(seg, th1, th2, phi1, phi2, r, cx, cy, jac):
    """Fill jac (6,) with Jn (2), Jt (2), the contact point (2): the normal and tangential rows of J_P [l/rad].

    P is the touching segment's point closest to the centre, taken as a
    material point of its link; n points from the centre to P, t = rot90(n).
    Jn = n^T dP/dth is also the gradient of the gap (the circle is fixed).
    """
    ax, ay, bx, by, jx, jy = _segment(seg, th1, th2, phi1, phi2)
    _, t = gap(seg, th1, th2, phi1, phi2, r, cx, cy)
    px = ax + t * (bx - ax)
    py = ay + t * (by - ay)
    d = math.hypot(px - cx, py - cy)
    nx = (px - cx) / d
    ny = (py - cy) / d
    tx = -ny
    ty = nx
    # dP/dth1 = z x P; dP/dth2 = z x (P - J) on link 2, zero on link 1
    c1x = -py
    c1y = px
    if seg == 2:
        c2x = -(py - jy)
        c2y = px - jx
    else:
        c2x = 0.0
        c2y = 0.0
    jac[0] = nx * c1x + ny * c1y
    jac[1] = nx * c2x + ny * c2y
    jac[2] = tx * c1x + ty * c1y
    jac[3] = tx * c2x + ty * c2y
    jac[4] = px
    jac[5] = py


@njit(cache=True)
def slide(seg, d, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac):
    """Sliding flow on segment seg in direction d (+1 or -1 along v): ok, lam, f_n, f_t, v1, v2.

    v = (-Jn2, Jn1) / |Jn| is the manifold's unit tangent; thdot = lam v with
    friction opposing the slip d (Jt . v): the joint equations
    ``lam K v - f_n (Jn + s Jt) = -K th``, s = -mu sign(d Jt . v), a 2x2 system.
    """
    contact_jacobian(seg, th1, th2, phi1, phi2, r, cx, cy, jac)
    jn1 = jac[0]
    jn2 = jac[1]
    nrm = math.hypot(jn1, jn2)
    if nrm < 1e-14:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    v1 = -jn2 / nrm
    v2 = jn1 / nrm
    w = jac[2] * v1 + jac[3] * v2
    s = 0.0 if abs(w) < 1e-14 else -mu * math.copysign(1.0, d * w)
    a11 = kr * v1
    a21 = v2
    a12 = -(jn1 + s * jac[2])
    a22 = -(jn2 + s * jac[3])
    b1 = -kr * th1
    b2 = -th2
    det = a11 * a22 - a12 * a21
    if abs(det) < 1e-14:
        return False, 0.0, 0.0, 0.0, v1, v2
    lam = (b1 * a22 - a12 * b2) / det
    fn = (a11 * b2 - a21 * b1) / det
    return True, lam, fn, s * fn, v1, v2


@njit(cache=True)
def rest_force(seg, th1, th2, phi1, phi2, kr, r, cx, cy, jac):
    """The contact force that holds the finger at rest on segment seg: ok, f_n, f_t (K th = Jn f_n + Jt f_t).

    On link 1 nothing loads joint 2, so rest needs th2 = 0, and friction along
    link 1 has no moment about the base: the force is f_n alone.
    """
    contact_jacobian(seg, th1, th2, phi1, phi2, r, cx, cy, jac)
    if seg == 1:
        if abs(th2) > 1e-10 or abs(jac[0]) < 1e-14:
            return False, 0.0, 0.0
        return True, kr * th1 / jac[0], 0.0
    det = jac[0] * jac[3] - jac[2] * jac[1]
    if abs(det) < 1e-14:
        return False, 0.0, 0.0
    fn = (kr * th1 * jac[3] - jac[2] * th2) / det
    ft = (jac[0] * th2 - kr * th1 * jac[1]) / det
    return True, fn, ft


@njit(cache=True)
def _project(seg, th1, th2, phi1, phi2, r, cx, cy, jac):
    """Move (th1, th2) onto the contact manifold g = 0 along the gap's gradient: ok, th1, th2."""
    for _ in range(20):
        g, _ = gap(seg, th1, th2, phi1, phi2, r, cx, cy)
        if abs(g) <= GAP_TOL * 0.1:
            return True, th1, th2
        contact_jacobian(seg, th1, th2, phi1, phi2, r, cx, cy, jac)
        nn = jac[0] * jac[0] + jac[1] * jac[1]
        if nn < 1e-24:
            return False, th1, th2
        th1 -= g * jac[0] / nn
        th2 -= g * jac[1] / nn
    g, _ = gap(seg, th1, th2, phi1, phi2, r, cx, cy)
    return abs(g) <= GAP_TOL, th1, th2


@njit(cache=True)
def _trace(trace, k, th1, th2, mode):
    if k < trace.shape[0]:
        trace[k, 0] = th1
        trace[k, 1] = th2
        trace[k, 2] = mode
        return k + 1
    return k


@njit(cache=True)
def _choose(seg, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, probe):
    """The sliding direction the flow takes from (th1, th2) on segment seg (0: none is admissible).

    A direction d is admissible where, a probe displacement along it, the flow
    moves on in d (lam d > 0) with f_n >= 0; of two, the faster one.
    """
    best = 0.0
    best_rate = 0.0
    for d in (1.0, -1.0):
        ok, _, _, _, v1, v2 = slide(seg, d, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac)
        if not ok:
            continue
        q1 = th1
        q2 = th2
        if probe > 0.0:
            ok, q1, q2 = _project(seg, th1 + d * probe * v1, th2 + d * probe * v2, phi1, phi2, r, cx, cy, jac)
            if not ok:
                continue
        ok, lam, fn, _, _, _ = slide(seg, d, q1, q2, phi1, phi2, kr, r, mu, cx, cy, jac)
        if ok and lam * d > 0.0 and fn >= 0.0 and lam * d > best_rate:
            best = d
            best_rate = lam * d
    return best


@njit(cache=True)
def _separates(seg, th1, th2, phi1, phi2, r, cx, cy, jac):
    """Whether the free flow thdot = -th moves the contact on segment seg off the object."""
    contact_jacobian(seg, th1, th2, phi1, phi2, r, cx, cy, jac)
    return -(jac[0] * th1 + jac[1] * th2) > 1e-13 * (1.0 + abs(th1) + abs(th2))


@njit(cache=True)
def _finish(out, code, th1, th2, seg, t, fn, ft, k):
    out[J_CODE] = code
    out[J_TH1] = th1
    out[J_TH2] = th2
    out[J_SEG] = seg
    out[J_T] = t
    out[J_FN] = fn
    out[J_FT] = ft
    out[J_NTRACE] = k
    return code


@njit(cache=True)
def _land(seg, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, out, k):
    """At a new touch: rest if a force in the cone holds the finger there (JUMP_LANDED); 0 to slide on."""
    ok, fn, ft = rest_force(seg, th1, th2, phi1, phi2, kr, r, cx, cy, jac)
    if ok and fn >= 0.0 and abs(ft) <= mu * fn:
        _, t = gap(seg, th1, th2, phi1, phi2, r, cx, cy)
        return _finish(out, JUMP_LANDED, th1, th2, seg, t, fn, ft, k)
    return -1


@njit(cache=True)
def flow(phi1, phi2, kr, r, mu, cx, cy, th1, th2, seg0, trace, out):
    """The jump from (th1, th2) [rad] in contact on segment seg0 (1 or 2) at frozen travel; returns its code.

    The object's centre is (cx, cy) [l]. out (NJ,) receives the end: code,
    configuration, contact segment and parameter, and the contact force there
    (f_n, f_t per unit k2); trace (m, 3) the flow's configurations (th1, th2,
    mode) as far as it holds them, out[J_NTRACE] of them.
    """
    jac = np.empty(6)
    out[:] = 0.0
    k = _trace(trace, 0, th1, th2, seg0)
    # the departure from the lost equilibrium
    if _separates(seg0, th1, th2, phi1, phi2, r, cx, cy, jac):
        mode = MODE_FREE
        d = 0.0
    else:
        mode = seg0
        d = _choose(seg0, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, DEPART)
        if d == 0.0:
            return _finish(out, JUMP_BLOCKED, th1, th2, seg0, 0.0, 0.0, 0.0, k)
    lifted = seg0  # the segment that has just left the object, until it clears LIFT_GAP
    changes = 0
    steps = 0
    while True:
        if changes > MAX_MODES or steps > MAX_STEPS:
            return _finish(out, JUMP_ENDLESS, th1, th2, mode, 0.0, 0.0, 0.0, k)
        if mode == MODE_FREE:
            # th(s) = s th0: steps in s small enough for STEP, first touch by bisection
            t1 = th1
            t2 = th2
            big = max(abs(t1), abs(t2))
            if big < 1e-15:
                return _finish(out, JUMP_REST_FREE, 0.0, 0.0, 0, 0.0, 0.0, 0.0, k)
            ds = min(0.05, STEP / big)
            s = 1.0
            hit = 0
            while s > 0.0:
                steps += 1
                s_new = max(0.0, s - ds)
                for sg in (1, 2):
                    g, _ = gap(sg, s_new * t1, s_new * t2, phi1, phi2, r, cx, cy)
                    if sg == lifted and g > LIFT_GAP:
                        lifted = 0
                    if g < (-LIFT_GAP if sg == lifted else -GAP_TOL):
                        hit = sg
                if hit:
                    lo = s_new  # penetrating
                    hi = s
                    while hi - lo > BISECT_TOL:
                        m = 0.5 * (lo + hi)
                        g, _ = gap(hit, m * t1, m * t2, phi1, phi2, r, cx, cy)
                        if g < 0.0:
                            lo = m
                        else:
                            hi = m
                    th1 = hi * t1
                    th2 = hi * t2
                    _, th1, th2 = _project(hit, th1, th2, phi1, phi2, r, cx, cy, jac)
                    break
                s = s_new
                k = _trace(trace, k, s * t1, s * t2, MODE_FREE)
            if not hit:
                return _finish(out, JUMP_REST_FREE, 0.0, 0.0, 0, 0.0, 0.0, 0.0, k)
            # the touch: the other segment touching too is a second contact
            other = 3 - hit
            g, _ = gap(other, th1, th2, phi1, phi2, r, cx, cy)
            if g < -GAP_TOL:
                _, t = gap(hit, th1, th2, phi1, phi2, r, cx, cy)
                return _finish(out, JUMP_TWO_POINT, th1, th2, hit, t, 0.0, 0.0, k)
            mode = hit
            changes += 1
            k = _trace(trace, k, th1, th2, mode)
            if _land(mode, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, out, k) >= 0:
                return JUMP_LANDED
            d = _choose(mode, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, 0.0)
            if d == 0.0:
                return _finish(out, JUMP_BLOCKED, th1, th2, mode, 0.0, 0.0, 0.0, k)
            continue
        # sliding on segment `mode` in direction d
        seg = mode
        ok, lam, fn, ft, v1, v2 = slide(seg, d, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac)
        if not ok:
            return _finish(out, JUMP_BLOCKED, th1, th2, seg, 0.0, 0.0, 0.0, k)
        steps += 1
        h = STEP
        ev, n1, n2, lam_n, fn_n, ft_n = _slide_step(seg, d, th1, th2, v1, v2, h, phi1, phi2, kr, r, mu, cx, cy, jac)
        if ev == 0:
            th1 = n1
            th2 = n2
            k = _trace(trace, k, th1, th2, mode)
            continue
        # locate the event along the step
        lo = 0.0
        hi = h
        for _ in range(60):
            m = 0.5 * (lo + hi)
            e, _, _, _, _, _ = _slide_step(seg, d, th1, th2, v1, v2, m, phi1, phi2, kr, r, mu, cx, cy, jac)
            if e == 0:
                lo = m
            else:
                hi = m
                ev = e
            if hi - lo <= BISECT_TOL * h:
                break
        e, th1, th2, lam_n, fn_n, ft_n = _slide_step(seg, d, th1, th2, v1, v2, lo, phi1, phi2, kr, r, mu, cx, cy,
                                                     jac)
        k = _trace(trace, k, th1, th2, mode)
        _, t = gap(seg, th1, th2, phi1, phi2, r, cx, cy)
        if ev == 1:  # the flow stops: a contact at rest with its force on the cone's boundary
            return _finish(out, JUMP_LANDED, th1, th2, seg, t, fn_n, ft_n, k)
        if ev == 2:  # the normal force falls to zero: the contact lifts off
            mode = MODE_FREE
            lifted = seg
            changes += 1
            continue
        if ev == 3:
            return _finish(out, JUMP_TWO_POINT, th1, th2, seg, t, fn_n, ft_n, k)
        if ev == 4:
            return _finish(out, JUMP_A1_ZERO, th1, th2, seg, t, fn_n, ft_n, k)
        if ev == 5:
            return _finish(out, JUMP_A1_PI, th1, th2, seg, t, fn_n, ft_n, k)
        if ev == 6:  # the contact reaches the knee: it goes on on the other link
            mode = 3 - seg
            changes += 1
            d = _choose(mode, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, 0.0)
            if _land(mode, th1, th2, phi1, phi2, kr, r, mu, cx, cy, jac, out, k) >= 0:
                return JUMP_LANDED
            if d == 0.0:
                return _finish(out, JUMP_BLOCKED, th1, th2, mode, 0.0, 0.0, 0.0, k)
            continue
        return _finish(out, JUMP_BLOCKED, th1, th2, seg, t, fn_n, ft_n, k)


@njit(cache=True)
def _slide_step(seg, d, th1, th2, v1, v2, h, phi1, phi2, kr, r, mu, cx, cy, jac):
    """A sliding step of length h along d v, projected onto the manifold: event, th1, th2, lam, f_n, f_t.

    Events: 0 none, 1 the flow stops (lam d <= 0), 2 f_n < 0, 3 a second
    contact, 4 a1 < 0, 5 a1 > pi, 6 the contact at the knee, 7 off the manifold.
    """
    ok, n1, n2 = _project(seg, th1 + d * h * v1, th2 + d * h * v2, phi1, phi2, r, cx, cy, jac)
    if not ok:
        return 7, th1, th2, 0.0, 0.0, 0.0
    a1 = phi1 + n1
    if a1 < 0.0:
        return 4, n1, n2, 0.0, 0.0, 0.0
    if a1 > math.pi:
        return 5, n1, n2, 0.0, 0.0, 0.0
    g, t_other = gap(3 - seg, n1, n2, phi1, phi2, r, cx, cy)
    _, t = gap(seg, n1, n2, phi1, phi2, r, cx, cy)
    at_knee = (seg == 2 and t <= 0.0) or (seg == 1 and t >= 1.0)
    if at_knee:
        return 6, n1, n2, 0.0, 0.0, 0.0
    if g < -GAP_TOL:
        return 3, n1, n2, 0.0, 0.0, 0.0
    ok, lam, fn, ft, _, _ = slide(seg, d, n1, n2, phi1, phi2, kr, r, mu, cx, cy, jac)
    if not ok:
        return 7, n1, n2, 0.0, 0.0, 0.0
    if fn < 0.0:
        return 2, n1, n2, lam, fn, ft
    if lam * d <= 0.0:
        return 1, n1, n2, lam, fn, ft
    return 0, n1, n2, lam, fn, ft


@njit(cache=True)
def next_touch(phi1, phi2, r, xc, yc_now):
    """Where the circle descending along x = xc from centre height yc_now meets the rest finger next.

    Returns the site (0 link 1, 1 link 2, 2 tip, 3 none: the order of the
    kernel's SITE_*), the centre height [l] and the parameter (s along the
    link, or the tip's contact angle): each segment is touched first at its
    upper tangent point or an end point; the highest touch below yc_now wins.
    """
    a2 = phi1 + phi2
    jx = math.cos(phi1)
    jy = math.sin(phi1)
    tx = jx + math.cos(a2)
    ty = jy + math.sin(a2)
    best = -math.inf
    site = 3
    param = 0.0
    below = yc_now - 1e-12
    for seg in (1, 2):
        ax = 0.0 if seg == 1 else jx
        ay = 0.0 if seg == 1 else jy
        ang = phi1 if seg == 1 else a2
        c = math.cos(ang)
        if c > 1e-12:
            s = (xc - ax + r * math.sin(ang)) / c
            if 0.0 <= s <= 1.0:
                yc = ay + s * math.sin(ang) + r * c
                if best < yc < below:
                    best = yc
                    site = seg - 1
                    param = s
    for ex, ey, es, ep in ((tx, ty, 2, 0.0), (jx, jy, 0, 1.0), (0.0, 0.0, 0, 0.0)):
        if abs(xc - ex) <= r:
            yc = ey + math.sqrt(r * r - (xc - ex) ** 2)
            if best < yc < below:
                best = yc
                site = es
                param = math.asin((tx - xc) / r) if es == 2 else ep
    return site, best, param
