"""The push: the continuation of one right finger's equilibrium path in travel (problem.md sections 2 and 4).

:func:`push` is a loop over named steps: from first contact
(:func:`_start`), step on in the current contact state until an event and
locate it (:func:`_next_event`); end the push there (:func:`_ends_at`), or
choose the state that continues the path (:func:`_next_state`); where none
does, the equilibrium is lost, and :func:`_lost` is the one exit for that:
jam rule 'stop' ends the push jammed, 'snap' jumps (:mod:`.jump`) and goes on.

Each state is solved exactly at each step (:mod:`.solve`), so the step only
decides how finely events are looked for; each event is then located by
bisection to Y_TOL in travel. A step whose solution moves the finger by more
than ``dth_max`` is halved, and a path that cannot be continued by ever
smaller steps has no solution there.

Every kernel function takes the push's numbers as the parameter array p and
its running values as named slots of arrays (:mod:`.tables`): the march m,
the state references ref, the solution rows x, the records path, contacts,
snaps and info.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .actuate import actuate
from .geometry import first_contact
from .jump import CHATTER, CHATTER_TRAVEL, relabel, snap
from .record import contact, record, two_point
from .solve import reach, solve
from .states import GEOM_TOL, enter, evaluate, exit_state, has_unknown, site_of_state, touch, violation
from .tables import (
    END_DEFLECTION_LIMIT, END_ERROR, END_JAMMED, END_NO_CONTACT, END_RELEASED, END_TWO_POINT, EV_A1_PI,
    EV_A1_ZERO, EV_CONE, EV_FACE, EV_FN, EV_NONE, EV_NO_SOLUTION, EV_PASSED, EV_SECOND, EV_SLIP, EV_STEP_LIMIT,
    FN, FREE, FT, I_ENDING, I_MESSAGE, I_NCONTACTS, I_SITE, I_SNAPS, I_SWITCHES, I_TRAVEL, I_TRIED, I_YC0,
    M_CHATTER, M_H, M_HI, M_JUMPS, M_KIND, M_LAST_JUMP, M_LAST_SWITCH, M_N, M_Q_PREV, M_SWITCHES, M_TH1_PREV,
    M_TH2_PREV, M_TRIED, M_Y, M_Y_FACE, M_Y_PREV, MSG_A1_PI, MSG_A1_ZERO, MSG_CHATTER, MSG_FACE,
    MSG_FACE_AT_CONTACT, MSG_FACE_FIRST, MSG_FN_ZERO, MSG_NONE, MSG_NO_CONTACT, MSG_NO_CONTINUATION, MSG_PASSED,
    MSG_REVERSAL, MSG_STEP_LIMIT, MSG_TWO_POINT, NM, NREF, NSOL, NX, P_ACTUATE, P_DTH_MAX, P_H_MAX, P_MU, P_R,
    P_SNAP, P_XC, P_YC0, PATH_STATE, PX, PY, Q, R_BRANCH, R_GRACE, R_SIGMA, SITE_LINK1, SITE_NONE, TH1, TH2,
    TWO_POINT, X_MID, X_SOL, X_TRIAL, X_WORK,
)

Y_TOL = 1e-11  # event location in travel [l]
H_MIN = 1e-10  # smallest travel increment before declaring no continuation [l]
H_START = 1e-8  # the first step after first contact, a switch or a jump [l], grown fast: a straight
# finger's deflection goes as sqrt(travel) at first
PREDICTOR_RATIO = 0.25  # largest predictor error, as a fraction of the predicted change
# At a slip reversal, sticking and sliding have the same velocity, so the sticking force only grazes
# the cone boundary: whether it enters the cone is decided at this travel beyond, above the noise.
REVERSAL_PROBE = 1e-5  # [l]


@njit(cache=True)
def push(p0, path, contacts, snaps, info):
    """One right finger's push (parameters p0, :func:`.tables.params`); returns the number of recorded steps.

    Fills path (nmax, NPATH) with one row a step (a jump records its
    configurations before and after as two rows at the same travel), contacts
    (2, NCONTACT) with the final contacts, snaps (smax, NSNAP) with the jumps,
    and info (NINFO,) with the push's summary.
    """
    p = p0.copy()
    ref = np.zeros(NREF)
    ref[R_BRANCH] = 1.0
    ref[R_GRACE] = -1.0
    x = np.zeros((NX, NSOL))
    m = np.zeros(NM)
    info[:] = 0.0
    contacts[:, :] = 0.0
    if not _start(p, m, ref, x, path, contacts, info):
        return int(m[M_N])
    while True:
        ev = _next_event(p, m, ref, x, path)
        if _ends_at(ev, p, m, x, path, contacts, info):
            break
        lost = _next_state(ev, p, m, ref, x, path, snaps)
        if lost != MSG_NONE and not _lost(lost, p, m, ref, x, path, contacts, snaps, info):
            break
    _finish(p, m, x, contacts, info)
    return int(m[M_N])


@njit(cache=True)
def _start(p, m, ref, x, path, contacts, info):
    """First contact: the touched state, solved, and the march set up; False where the push ends there."""
    sol = x[X_SOL]
    site, yc0, param = first_contact(p)
    info[I_SITE] = site
    info[I_YC0] = yc0
    if site == SITE_NONE or yc0 < p[P_R] - GEOM_TOL:
        info[I_ENDING] = END_NO_CONTACT
        info[I_SITE] = SITE_NONE
        info[I_YC0] = math.nan
        info[I_MESSAGE] = MSG_FACE_FIRST if site != SITE_NONE else MSG_NO_CONTACT
        return False
    p[P_YC0] = yc0
    kind = touch(site, param, 0.0, p, ref, sol)
    m[M_N] = record(path, 0, 0.0, kind, sol)
    contact(contacts, 0, site, sol[PX], sol[PY], p[P_XC], yc0)
    info[I_NCONTACTS] = 1
    if yc0 - p[P_R] <= GEOM_TOL:  # only link 1 lying on the face (phi1 = 0) is touched: nothing deflects
        info[I_ENDING] = END_NO_CONTACT
        info[I_MESSAGE] = MSG_FACE_AT_CONTACT
        return False
    if site == SITE_LINK1 and p[P_ACTUATE] != 0.0:
        m[M_N] = actuate(param, p, path, contacts, info, int(m[M_N]))
        return False
    if not evaluate(kind, sol[Q], 0.0, p, ref, sol):
        info[I_ENDING] = END_ERROR
        return False
    m[M_KIND] = kind
    m[M_Y_FACE] = yc0 - p[P_R]
    m[M_H] = H_START
    m[M_Q_PREV] = sol[Q]
    m[M_Y_PREV] = -1.0
    m[M_LAST_SWITCH] = -1.0
    m[M_LAST_JUMP] = -1.0
    return True


@njit(cache=True)
def _try(kind, y, y_new, n, p, m, ref, x, path):
    """Solve state kind at y_new from the predicted unknown: whether the step holds.

    It holds where it moves th1 and th2 by at most dth_max and, after a step
    in the same state, stays on the predicted branch (another branch can pass
    within dth_max: on one smooth branch the linear predictor's error is
    second order, small against the step's own change).
    """
    sol = x[X_SOL]
    trial = x[X_TRIAL]
    dth_max = p[P_DTH_MAX]
    y_prev = m[M_Y_PREV]
    guess = sol[Q]
    predicted = y_prev >= 0.0 and has_unknown(kind) and path[n - 1, PATH_STATE] == kind
    w = 0.0
    if predicted:
        w = (y_new - y) / (y - y_prev)
        guess = sol[Q] + (sol[Q] - m[M_Q_PREV]) * w
    ok = solve(kind, guess, y_new, p, ref, trial, x[X_WORK])
    if ok:
        ok = abs(trial[TH1] - sol[TH1]) <= dth_max and abs(trial[TH2] - sol[TH2]) <= dth_max
        if ok and predicted:
            for now, before, new in ((sol[TH1], m[M_TH1_PREV], trial[TH1]), (sol[TH2], m[M_TH2_PREV], trial[TH2])):
                change = (now - before) * w
                ok = ok and abs(new - now - change) <= PREDICTOR_RATIO * abs(change) + 1e-9
    return ok


@njit(cache=True)
def _locate(ev, ok, kind, y, y_new, p, ref, x):
    """The largest travel in (y, y_new) at which state kind still holds (x[X_SOL] moved there): ev, lo, hi.

    ev: the event beyond, the first seen where the state is reached; where the
    state cannot be reached, the event already seen beyond stands.
    """
    sol = x[X_SOL]
    trial = x[X_TRIAL]
    mid = x[X_MID]
    work = x[X_WORK]
    lo = y
    hi = y_new
    slope = (trial[Q] - sol[Q]) / (y_new - y) if ok and has_unknown(kind) else 0.0
    while hi - lo > Y_TOL:
        ym = 0.5 * (lo + hi)
        if reach(kind, sol, lo, ym, slope, p, ref, mid, work):
            e = violation(kind, mid, ym, p, ref, work)
            if e == EV_NONE:
                lo = ym
                sol[:] = mid
                continue
            ev = e
        hi = ym
    return ev, lo, hi


@njit(cache=True)
def _next_event(p, m, ref, x, path):
    """Step on in state m[M_KIND] until an event, located; the event (EV_FACE where the object reaches the face)."""
    sol = x[X_SOL]
    trial = x[X_TRIAL]
    nmax = path.shape[0]
    kind = int(m[M_KIND])
    n = int(m[M_N])
    y = m[M_Y]
    h = m[M_H]
    y_face = m[M_Y_FACE]
    h_max = p[P_H_MAX]
    while True:
        if n >= nmax - 2 or m[M_TRIED] > 20 * nmax:
            ev = EV_STEP_LIMIT
            break
        y_new = min(y + h, y_face)
        m[M_TRIED] += 1
        ok = _try(kind, y, y_new, n, p, m, ref, x, path)
        if not ok:
            if y_new - y > H_MIN:
                h = 0.5 * (y_new - y)
                continue
            ev = EV_NO_SOLUTION
        else:
            ev = violation(kind, trial, y_new, p, ref, x[X_WORK])
        if ev == EV_NONE:
            m[M_Q_PREV] = sol[Q]
            m[M_TH1_PREV] = sol[TH1]
            m[M_TH2_PREV] = sol[TH2]
            m[M_Y_PREV] = y
            sol[:] = trial
            y = y_new
            n = record(path, n, y, kind, sol)
            if y >= y_face:
                ev = EV_FACE
                break
            h = min((4.0 if h < 0.01 * h_max else 1.6) * h, h_max)
            continue
        ev, lo, hi = _locate(ev, ok, kind, y, y_new, p, ref, x)
        m[M_HI] = hi
        if lo > y:
            m[M_Y_PREV] = -1.0
            y = lo
            n = record(path, n, y, kind, sol)
        if ev != EV_SECOND and ev != EV_A1_ZERO and y_face - y <= 1e-9:
            # anything else within rounding of the face is the object reaching it (and at xc = 0 on
            # link 1 the tangent from the base degenerates there)
            ev = EV_FACE
        break
    m[M_Y] = y
    m[M_H] = h
    m[M_N] = n
    return ev


@njit(cache=True)
def _ends(info, ending, message):
    info[I_ENDING] = ending
    info[I_MESSAGE] = message
    return True


@njit(cache=True)
def _ends_at(ev, p, m, x, path, contacts, info):
    """Whether event ev ends the push (info then holds the ending)."""
    if ev == EV_FACE:
        return _ends(info, END_DEFLECTION_LIMIT, MSG_FACE)
    if ev == EV_STEP_LIMIT:
        return _ends(info, END_ERROR, MSG_STEP_LIMIT)
    if ev == EV_A1_ZERO or ev == EV_A1_PI:
        return _ends(info, END_DEFLECTION_LIMIT, MSG_A1_ZERO if ev == EV_A1_ZERO else MSG_A1_PI)
    if ev == EV_SECOND:
        n = int(m[M_N])
        two_point(int(m[M_KIND]), x[X_SOL], m[M_Y], p, contacts, info)
        path[n - 1, PATH_STATE] = TWO_POINT
        return _ends(info, END_TWO_POINT, MSG_TWO_POINT)
    if ev == EV_FN or ev == EV_PASSED:
        return _ends(info, END_RELEASED, MSG_FN_ZERO if ev == EV_FN else MSG_PASSED)
    return False


@njit(cache=True)
def _next_state(ev, p, m, ref, x, path, snaps):
    """Switch to the state that continues the path after event ev; MSG_NONE, or why no state does.

    A switch at the very travel of the last jump, before any step, is the state the push goes on in from
    that jump's landing (a rest on the cone boundary that the push drives out of the cone goes on sliding),
    so it becomes the jump's recorded landed state (:func:`.jump.relabel`).
    """
    if ev == EV_NO_SOLUTION:
        return MSG_NO_CONTINUATION
    sol = x[X_SOL]
    trial = x[X_TRIAL]
    mid = x[X_MID]
    work = x[X_WORK]
    kind = int(m[M_KIND])
    y = m[M_Y]
    if ev == EV_CONE:
        # leave the cone on the side the force is heading: the one sliding direction through this point
        solve(kind, sol[Q], m[M_HI], p, ref, mid, work)
        ref[R_SIGMA] = 1.0 if mid[FT] >= 0.0 else -1.0
    new = exit_state(kind, ev)
    m[M_CHATTER] = m[M_CHATTER] + 1.0 if y - m[M_LAST_SWITCH] < CHATTER_TRAVEL else 0.0
    m[M_LAST_SWITCH] = y
    m[M_SWITCHES] += 1.0
    if m[M_CHATTER] >= CHATTER:
        return MSG_CHATTER
    q0 = enter(new, sol, y, p, ref, work)
    if not solve(new, q0, y, p, ref, trial, work):
        return MSG_NO_CONTINUATION
    if ev == EV_SLIP:
        # decide the graze: the stick must be inside the cone a little further on
        if not reach(new, trial, y, y + REVERSAL_PROBE, 0.0, p, ref, mid, work) or \
                p[P_MU] * mid[FN] - abs(mid[FT]) < 0.0:
            return MSG_REVERSAL
        ref[R_GRACE] = y + REVERSAL_PROBE
    m[M_KIND] = new
    sol[:] = trial
    m[M_N] = record(path, int(m[M_N]), y, new, sol)
    m[M_H] = H_START
    if m[M_JUMPS] > 0.0 and y == m[M_LAST_JUMP]:
        relabel(snaps, int(m[M_JUMPS]) - 1, new)
    return MSG_NONE


@njit(cache=True)
def _lost(message, p, m, ref, x, path, contacts, snaps, info):
    """The one exit for a lost equilibrium: 'snap' jumps (True where the push goes on), 'stop' ends it jammed."""
    if p[P_SNAP] != 0.0:
        if snap(p, m, ref, x, path, contacts, snaps, info):
            m[M_Y_PREV] = -1.0
            m[M_H] = H_START
            return True
        return False
    _ends(info, END_JAMMED, message)
    return False


@njit(cache=True)
def _finish(p, m, x, contacts, info):
    """The final contact (unless the push ended in two-point contact, in error or free) and the summary."""
    kind = int(m[M_KIND])
    y = m[M_Y]
    if info[I_ENDING] != END_TWO_POINT and info[I_ENDING] != END_ERROR and kind != FREE:
        sol = x[X_SOL]
        contact(contacts, 0, site_of_state(kind), sol[PX], sol[PY], p[P_XC], p[P_YC0] - y)
        info[I_NCONTACTS] = 1
    info[I_TRAVEL] = y
    info[I_SWITCHES] = m[M_SWITCHES]
    info[I_TRIED] = m[M_TRIED]
    info[I_SNAPS] = m[M_JUMPS]
