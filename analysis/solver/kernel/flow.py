"""The jump's path: the frozen-travel flow of a finger whose equilibrium branch ended (problem.md section 2, item 4).

At frozen travel the finger follows the vanishing-viscosity limit of its joint
dynamics ``C thdot = -K th + J^T f`` with ``C = tau K`` (the engine's joint
damping proportional to stiffness). tau only scales time, so the flow is a
path in joint space, computed here with tau = 1:

- free: ``thdot = -th``, the straight line ``th(s) = s th0`` towards the rest
  pose (s from 1 to 0), until a link or the tip touches the object;
- one contact, active while the free flow would enter the object: the
  contact's normal velocity is zero, so the finger moves along the contact
  manifold ``g(th) = 0`` (g: distance from the object's centre to the touching
  link's segment, minus r), ``thdot = lam v`` with v the unit tangent of the
  manifold; ``lam`` and ``f_n >= 0`` follow from the two joint equations with
  the friction ``f_t = -mu f_n sign(slip)`` opposing the slip of the finger's
  material point. At a point contact with the object at rest, sticking means
  no motion at all, so a contact sticks exactly where the finger comes to
  rest: where ``lam`` falls to zero the force lies on the cone's boundary and
  balances the springs.

The flow ends at rest (the rest pose, or a contact at rest), at a second
contact (two-point contact), at the deflection limit, or blocked: no
admissible motion leaves the configuration (the free flow enters the object,
and neither sliding direction is consistent with ``f_n >= 0`` and friction
opposing the slip).

Units and frame as in :mod:`.geometry`; forces per unit k2 (``k1 = kr``,
``k2 = 1``); the object's centre is ``(xc, cy)``, cy = ``p[P_CY]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .geometry import gap, segment
from .tables import (
    J_CODE, J_FN, J_FT, J_NTRACE, J_SEG, J_T, J_TH1, J_TH2, JUMP_A1_PI, JUMP_A1_ZERO, JUMP_BLOCKED, JUMP_ENDLESS,
    JUMP_GOES_ON, JUMP_LANDED, JUMP_REST_FREE, JUMP_TWO_POINT, MODE_FREE, P_CY, P_KR, P_MU, P_PHI1, P_XC,
    SLIDE_A1_PI, SLIDE_A1_ZERO, SLIDE_KNEE, SLIDE_LIFTS, SLIDE_OFF, SLIDE_ON, SLIDE_SECOND, SLIDE_STOPS,
)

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
def contact_jacobian(seg, th1, th2, p, jac):
    """Fill jac (6,) with Jn (2), Jt (2), the contact point (2): the normal and tangential rows of J_P [l/rad].

    P is the touching segment's point closest to the centre, taken as a
    material point of its link; n points from the centre to P, t = rot90(n).
    Jn = n^T dP/dth is also the gradient of the gap (the circle is fixed).
    """
    cx = p[P_XC]
    cy = p[P_CY]
    ax, ay, bx, by, jx, jy = segment(seg, th1, th2, p)
    _, t = gap(seg, th1, th2, p)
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
def slide(seg, d, th1, th2, p, jac):
    """Sliding flow on segment seg in direction d (+1 or -1 along v): ok, lam, f_n, f_t, v1, v2.

    v = (-Jn2, Jn1) / |Jn| is the manifold's unit tangent; thdot = lam v with
    friction opposing the slip d (Jt . v): the joint equations
    ``lam K v - f_n (Jn + s Jt) = -K th``, s = -mu sign(d Jt . v), a 2x2 system.
    """
    contact_jacobian(seg, th1, th2, p, jac)
    jn1 = jac[0]
    jn2 = jac[1]
    nrm = math.hypot(jn1, jn2)
    if nrm < 1e-14:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    v1 = -jn2 / nrm
    v2 = jn1 / nrm
    w = jac[2] * v1 + jac[3] * v2
    s = 0.0 if abs(w) < 1e-14 else -p[P_MU] * math.copysign(1.0, d * w)
    a11 = p[P_KR] * v1
    a21 = v2
    a12 = -(jn1 + s * jac[2])
    a22 = -(jn2 + s * jac[3])
    b1 = -p[P_KR] * th1
    b2 = -th2
    det = a11 * a22 - a12 * a21
    if abs(det) < 1e-14:
        return False, 0.0, 0.0, 0.0, v1, v2
    lam = (b1 * a22 - a12 * b2) / det
    fn = (a11 * b2 - a21 * b1) / det
    return True, lam, fn, s * fn, v1, v2


@njit(cache=True)
def rest_force(seg, th1, th2, p, jac):
    """The contact force that holds the finger at rest on segment seg: ok, f_n, f_t (K th = Jn f_n + Jt f_t).

    On link 1 nothing loads joint 2, so rest needs th2 = 0, and friction along
    link 1 has no moment about the base: the force is f_n alone.
    """
    contact_jacobian(seg, th1, th2, p, jac)
    kr = p[P_KR]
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
def _project(seg, th1, th2, p, jac):
    """Move (th1, th2) onto the contact manifold g = 0 along the gap's gradient: ok, th1, th2."""
    for _ in range(20):
        g, _ = gap(seg, th1, th2, p)
        if abs(g) <= GAP_TOL * 0.1:
            return True, th1, th2
        contact_jacobian(seg, th1, th2, p, jac)
        nn = jac[0] * jac[0] + jac[1] * jac[1]
        if nn < 1e-24:
            return False, th1, th2
        th1 -= g * jac[0] / nn
        th2 -= g * jac[1] / nn
    g, _ = gap(seg, th1, th2, p)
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
def _choose(seg, th1, th2, p, jac, probe):
    """The sliding direction the flow takes from (th1, th2) on segment seg (0: none is admissible).

    A direction d is admissible where, a probe displacement along it, the flow
    moves on in d (lam d > 0) with f_n >= 0; of two, the faster one.
    """
    best = 0.0
    best_rate = 0.0
    for d in (1.0, -1.0):
        ok, _, _, _, v1, v2 = slide(seg, d, th1, th2, p, jac)
        if not ok:
            continue
        q1 = th1
        q2 = th2
        if probe > 0.0:
            ok, q1, q2 = _project(seg, th1 + d * probe * v1, th2 + d * probe * v2, p, jac)
            if not ok:
                continue
        ok, lam, fn, _, _, _ = slide(seg, d, q1, q2, p, jac)
        if ok and lam * d > 0.0 and fn >= 0.0 and lam * d > best_rate:
            best = d
            best_rate = lam * d
    return best


@njit(cache=True)
def _separates(seg, th1, th2, p, jac):
    """Whether the free flow thdot = -th moves the contact on segment seg off the object."""
    contact_jacobian(seg, th1, th2, p, jac)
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
def _land(seg, th1, th2, p, jac, out, k):
    """At a new touch: rest if a force in the cone holds the finger there (JUMP_LANDED); JUMP_GOES_ON to slide on."""
    ok, fn, ft = rest_force(seg, th1, th2, p, jac)
    if ok and fn >= 0.0 and abs(ft) <= p[P_MU] * fn:
        _, t = gap(seg, th1, th2, p)
        return _finish(out, JUMP_LANDED, th1, th2, seg, t, fn, ft, k)
    return JUMP_GOES_ON


@njit(cache=True)
def _fly(th1, th2, lifted, steps, p, jac, trace, k):
    """The free flight th(s) = s th0 in steps small enough for STEP, first touch located by bisection.

    Returns (hit, th1, th2, lifted, steps, k): the segment touched (0: none,
    the finger reaches its rest pose) and the touching configuration.
    """
    t1 = th1
    t2 = th2
    big = max(abs(t1), abs(t2))
    if big < 1e-15:
        return 0, th1, th2, lifted, steps, k
    ds = min(0.05, STEP / big)
    s = 1.0
    while s > 0.0:
        steps += 1
        s_new = max(0.0, s - ds)
        hit = 0
        for sg in (1, 2):
            g, _ = gap(sg, s_new * t1, s_new * t2, p)
            if sg == lifted and g > LIFT_GAP:
                lifted = 0
            if g < (-LIFT_GAP if sg == lifted else -GAP_TOL):
                hit = sg
        if hit:
            lo = s_new  # penetrating
            hi = s
            while hi - lo > BISECT_TOL:
                m = 0.5 * (lo + hi)
                g, _ = gap(hit, m * t1, m * t2, p)
                if g < 0.0:
                    lo = m
                else:
                    hi = m
            _, th1, th2 = _project(hit, hi * t1, hi * t2, p, jac)
            return hit, th1, th2, lifted, steps, k
        s = s_new
        k = _trace(trace, k, s * t1, s * t2, MODE_FREE)
    return 0, th1, th2, lifted, steps, k


@njit(cache=True)
def slide_step(seg, d, th1, th2, v1, v2, h, p, jac):
    """A sliding step of length h along d v, projected onto the manifold: event (SLIDE_*), th1, th2, lam, f_n, f_t."""
    ok, n1, n2 = _project(seg, th1 + d * h * v1, th2 + d * h * v2, p, jac)
    if not ok:
        return SLIDE_OFF, th1, th2, 0.0, 0.0, 0.0
    a1 = p[P_PHI1] + n1
    if a1 < 0.0:
        return SLIDE_A1_ZERO, n1, n2, 0.0, 0.0, 0.0
    if a1 > math.pi:
        return SLIDE_A1_PI, n1, n2, 0.0, 0.0, 0.0
    g, t_other = gap(3 - seg, n1, n2, p)
    _, t = gap(seg, n1, n2, p)
    at_knee = (seg == 2 and t <= 0.0) or (seg == 1 and t >= 1.0)
    if at_knee:
        return SLIDE_KNEE, n1, n2, 0.0, 0.0, 0.0
    if g < -GAP_TOL:
        return SLIDE_SECOND, n1, n2, 0.0, 0.0, 0.0
    ok, lam, fn, ft, _, _ = slide(seg, d, n1, n2, p, jac)
    if not ok:
        return SLIDE_OFF, n1, n2, 0.0, 0.0, 0.0
    if fn < 0.0:
        return SLIDE_LIFTS, n1, n2, lam, fn, ft
    if lam * d <= 0.0:
        return SLIDE_STOPS, n1, n2, lam, fn, ft
    return SLIDE_ON, n1, n2, lam, fn, ft


@njit(cache=True)
def _slide_on(seg, d, th1, th2, v1, v2, p, jac):
    """One sliding step of the flow, STEP long, cut at its first event by bisection: event, th1, th2, f_n, f_t."""
    h = STEP
    ev, n1, n2, _, fn_n, ft_n = slide_step(seg, d, th1, th2, v1, v2, h, p, jac)
    if ev == SLIDE_ON:
        return ev, n1, n2, fn_n, ft_n
    lo = 0.0
    hi = h
    for _ in range(60):
        m = 0.5 * (lo + hi)
        e, _, _, _, _, _ = slide_step(seg, d, th1, th2, v1, v2, m, p, jac)
        if e == SLIDE_ON:
            lo = m
        else:
            hi = m
            ev = e
        if hi - lo <= BISECT_TOL * h:
            break
    _, th1, th2, _, fn_n, ft_n = slide_step(seg, d, th1, th2, v1, v2, lo, p, jac)
    return ev, th1, th2, fn_n, ft_n


@njit(cache=True)
def _end_code(ev):
    """How a jump ends at sliding event ev (not SLIDE_ON, SLIDE_LIFTS or SLIDE_KNEE, where it goes on)."""
    if ev == SLIDE_STOPS:  # the flow stops: a contact at rest with its force on the cone's boundary
        return JUMP_LANDED
    if ev == SLIDE_SECOND:
        return JUMP_TWO_POINT
    if ev == SLIDE_A1_ZERO:
        return JUMP_A1_ZERO
    if ev == SLIDE_A1_PI:
        return JUMP_A1_PI
    return JUMP_BLOCKED


@njit(cache=True)
def flow(p, th1, th2, seg0, trace, out):
    """The jump from (th1, th2) [rad] in contact on segment seg0 (1 or 2) at frozen travel; returns its code.

    The object's centre is (p[P_XC], p[P_CY]) [l]. out (NJ,) receives the end:
    code, configuration, contact segment and parameter, and the contact force
    there (f_n, f_t per unit k2); trace (m, 3) the flow's configurations (th1,
    th2, mode) as far as it holds them, out[J_NTRACE] of them.
    """
    jac = np.empty(6)
    out[:] = 0.0
    k = _trace(trace, 0, th1, th2, seg0)
    mode = seg0
    d = 0.0
    if _separates(seg0, th1, th2, p, jac):  # the departure from the lost equilibrium
        mode = MODE_FREE
    else:
        d = _choose(seg0, th1, th2, p, jac, DEPART)
        if d == 0.0:
            return _finish(out, JUMP_BLOCKED, th1, th2, seg0, 0.0, 0.0, 0.0, k)
    lifted = seg0  # the segment that has just left the object, until it clears LIFT_GAP
    changes = 0
    steps = 0
    while True:
        if changes > MAX_MODES or steps > MAX_STEPS:
            return _finish(out, JUMP_ENDLESS, th1, th2, mode, 0.0, 0.0, 0.0, k)
        if mode == MODE_FREE:
            hit, th1, th2, lifted, steps, k = _fly(th1, th2, lifted, steps, p, jac, trace, k)
            if not hit:
                return _finish(out, JUMP_REST_FREE, 0.0, 0.0, 0, 0.0, 0.0, 0.0, k)
            g, _ = gap(3 - hit, th1, th2, p)  # the other segment touching too is a second contact
            if g < -GAP_TOL:
                _, t = gap(hit, th1, th2, p)
                return _finish(out, JUMP_TWO_POINT, th1, th2, hit, t, 0.0, 0.0, k)
            mode = hit
            changes += 1
            k = _trace(trace, k, th1, th2, mode)
            if _land(mode, th1, th2, p, jac, out, k) != JUMP_GOES_ON:
                return JUMP_LANDED
            d = _choose(mode, th1, th2, p, jac, 0.0)
            if d == 0.0:
                return _finish(out, JUMP_BLOCKED, th1, th2, mode, 0.0, 0.0, 0.0, k)
            continue
        seg = mode  # sliding on segment `mode` in direction d
        ok, _, _, _, v1, v2 = slide(seg, d, th1, th2, p, jac)
        if not ok:
            return _finish(out, JUMP_BLOCKED, th1, th2, seg, 0.0, 0.0, 0.0, k)
        steps += 1
        ev, th1, th2, fn_n, ft_n = _slide_on(seg, d, th1, th2, v1, v2, p, jac)
        k = _trace(trace, k, th1, th2, mode)
        if ev == SLIDE_ON:
            continue
        if ev == SLIDE_LIFTS:  # the normal force falls to zero: the contact lifts off
            mode = MODE_FREE
            lifted = seg
            changes += 1
            continue
        if ev == SLIDE_KNEE:  # the contact reaches the knee: it goes on on the other link
            mode = 3 - seg
            changes += 1
            d = _choose(mode, th1, th2, p, jac, 0.0)
            if _land(mode, th1, th2, p, jac, out, k) != JUMP_GOES_ON:
                return JUMP_LANDED
            if d == 0.0:
                return _finish(out, JUMP_BLOCKED, th1, th2, mode, 0.0, 0.0, 0.0, k)
            continue
        _, t = gap(seg, th1, th2, p)
        return _finish(out, _end_code(ev), th1, th2, seg, t, fn_n, ft_n, k)
