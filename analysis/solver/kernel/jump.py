"""The jump at a lost equilibrium (jam rule 'snap', problem.md section 2, item 4): where the finger lands.

At the travel where no contact state continues the path, the finger jumps
along the frozen-travel flow (:mod:`.flow`) and the push goes on from where it
comes to rest: the sticking state of the contact it rests on, or, after
springing back to the rest pose, the next touch of the approaching object.
The path then holds two steps at that travel, before and after. The jump's
recorded ``landed`` is the state the push goes on in: where the rest lies on
the friction cone's boundary and the continuation switches to sliding at the
same travel, that slide (:func:`relabel`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .flow import LIFT_GAP, flow
from .geometry import gap, next_touch, seg_closest
from .record import record, two_point
from .solve import solve
from .states import GEOM_TOL, _fill, enter, evaluate, touch
from .tables import (
    A1, A2, AUX, END_DEFLECTION_LIMIT, END_GOES_ON, END_JAMMED, END_RELEASED, END_TWO_POINT, FREE,
    I_ENDING, I_MESSAGE, J_FN, J_FT, J_SEG, J_T, J_TH1, J_TH2, JUMP_A1_PI, JUMP_A1_ZERO, JUMP_BLOCKED,
    JUMP_ENDLESS, JUMP_REST_FREE, JUMP_TWO_POINT, LINK1_SLIDE, LINK2_ROLL, LINK2_SLIDE, M_JUMP_ROW, M_JUMPS,
    M_KIND, M_LAST_JUMP, M_N, M_Y, MSG_A1_PI, MSG_A1_ZERO, MSG_FACE, MSG_NONE, MSG_NO_CONTINUATION, MSG_PASSED,
    MSG_SNAP_AT_REST, MSG_SNAP_BLOCKED, MSG_SNAP_CLEAR, MSG_SNAP_CYCLE, MSG_SNAP_ENDLESS, MSG_SNAP_KNEE,
    MSG_SNAP_LIMIT, MSG_SNAP_STRAIGHT, MSG_TWO_POINT, NJ, P_CY, P_PHI1, P_PHI2, P_R, P_XC, P_YC0, PX, PY, Q,
    S_LANDED, S_TH1_AFTER, S_TH1_BEFORE, S_TH2_AFTER, S_TH2_BEFORE, S_TRAVEL, SITE_LINK1, SITE_LINK2, SITE_NONE,
    SITE_TIP, TH1, TH2, TIP_SLIDE, TIP_STICK, TWO_POINT, X_MID, X_SOL, X_TRIAL, X_WORK,
)

CHATTER = 6  # state switches or jumps, each within CHATTER_TRAVEL of the last, before the push is jammed
CHATTER_TRAVEL = 1e-6  # [l]: a stick-slip cycle at a self-locking point advances by tolerances only
# A jump that cannot leave is told apart by where it is: the tip and link-2 states keep one knee branch
# (R_BRANCH, the knee bent outward), so their path ends where the knee straightens, the last located
# step within this of straight [rad]; a link-2 contact this close to the knee [l] needs f_n = -k2 th2 / s2,
# which grows without bound as the contact runs into the knee.
KNEE_STRAIGHT = 0.0035
KNEE_S = 1e-3


@njit(cache=True)
def pose(seg, th1, th2, fn, ft, y, p, out):
    """Fill out with the configuration (th1, th2) [rad] and its contact on segment seg (0: none, NaN point)."""
    out[:] = 0.0
    a1 = p[P_PHI1] + th1
    a2 = a1 + p[P_PHI2] + th2
    out[Q] = a1
    _fill(out, th1, th2, a1, a2, fn, ft)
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
def _touch_again(y, p, ref, trial):
    """After springing back to rest at travel y: the next touch, as _jump's (ending, message, landed, kind, y)."""
    cy = p[P_CY]
    # the rest finger touching the object already is touched now; else the next touch as it approaches
    g1, t1 = gap(1, 0.0, 0.0, p)
    g2, t2 = gap(2, 0.0, 0.0, p)
    if min(g1, g2) <= LIFT_GAP:
        yc = cy
        if g2 <= g1:
            site = SITE_TIP if t2 >= 1.0 - 1e-12 else SITE_LINK2
            param = t2
        else:
            site = SITE_LINK1
            param = t1
    else:
        site, yc, param = next_touch(p, cy)
    if site == SITE_NONE:
        return END_RELEASED, MSG_SNAP_CLEAR, FREE, FREE, y
    y_on = p[P_YC0] - yc
    if yc - p[P_R] <= GEOM_TOL:
        return END_DEFLECTION_LIMIT, MSG_FACE, FREE, FREE, y
    kind_on = touch(site, param, y_on, p, ref, trial)
    if not evaluate(kind_on, trial[Q], y_on, p, ref, trial):
        return END_JAMMED, MSG_NO_CONTINUATION, FREE, FREE, y
    return END_GOES_ON, MSG_NONE, FREE, kind_on, y_on


@njit(cache=True)
def _land(code, seg, on_tip, kind, y, p, ref, x):
    """Where the flow came to rest in contact (or ended there): _jump's (ending, message, landed, kind, y)."""
    sol = x[X_SOL]
    trial = x[X_TRIAL]
    sliding = LINK1_SLIDE if seg == 1 else (TIP_SLIDE if on_tip else LINK2_SLIDE)
    if seg == 2 and not on_tip:
        # the kernel's link-2 states hold the object on link 2's inner side (counter-clockwise from the
        # link); on the outer side the tip has passed around the object during the jump
        ux = math.cos(trial[A2])
        uy = math.sin(trial[A2])
        if ux * (p[P_CY] - math.sin(trial[A1])) - uy * (p[P_XC] - math.cos(trial[A1])) < 0.0:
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
    q0 = enter(landed, trial, y, p, ref, x[X_WORK])
    # the landed state, solved at this travel, must be the configuration the flow came to rest in
    if not solve(landed, q0, y, p, ref, trial, x[X_WORK]) or abs(trial[TH1] - th1) + abs(trial[TH2] - th2) > 1e-6:
        return END_JAMMED, MSG_NO_CONTINUATION, landed, landed, y
    if landed == kind and abs(trial[TH1] - sol[TH1]) + abs(trial[TH2] - sol[TH2]) < 1e-9:
        return END_JAMMED, MSG_SNAP_BLOCKED, kind, kind, y
    return END_GOES_ON, MSG_NONE, landed, landed, y


@njit(cache=True)
def _jump(kind, y, p, ref, x):
    """The jump at travel y from the lost equilibrium x[X_SOL] of state kind.

    Runs the frozen-travel flow and fills x[X_TRIAL] with the configuration
    where the finger comes to rest, solved in the state it landed in. Returns
    (ending, message, landed, kind_on, y_on): ending END_GOES_ON where the push
    goes on, in state kind_on from travel y_on (after landing: the landed state
    at y; after springing back to the rest pose: the state of the next touch of
    the approaching object, x[X_TRIAL] then holding it); otherwise the ending
    and message that end the push there (END_JAMMED: the jump cannot leave,
    x[X_TRIAL] unset).
    """
    sol = x[X_SOL]
    p[P_CY] = p[P_YC0] - y
    if abs(sol[TH1]) + abs(sol[TH2]) < 1e-12:
        # at the rest pose the springs hold no energy: there is nothing to relax
        return END_JAMMED, MSG_SNAP_AT_REST, kind, kind, y
    jout = np.zeros(NJ)
    code = flow(p, sol[TH1], sol[TH2], 1 if kind == LINK1_SLIDE else 2, np.zeros((0, 3)), jout)
    if code == JUMP_BLOCKED:
        if abs(sol[A2] - sol[A1]) < KNEE_STRAIGHT:
            return END_JAMMED, MSG_SNAP_STRAIGHT, kind, kind, y
        if (kind == LINK2_ROLL or kind == LINK2_SLIDE) and sol[AUX] < KNEE_S:
            return END_JAMMED, MSG_SNAP_KNEE, kind, kind, y
        return END_JAMMED, MSG_SNAP_BLOCKED, kind, kind, y
    if code == JUMP_ENDLESS:
        return END_JAMMED, MSG_SNAP_ENDLESS, kind, kind, y
    seg = int(jout[J_SEG])
    pose(seg, jout[J_TH1], jout[J_TH2], jout[J_FN], jout[J_FT], y, p, x[X_TRIAL])
    if code == JUMP_REST_FREE:
        return _touch_again(y, p, ref, x[X_TRIAL])
    return _land(code, seg, seg == 2 and jout[J_T] >= 1.0 - 1e-12, kind, y, p, ref, x)


@njit(cache=True)
def relabel(snaps, k, state):
    """Jump k's landed state becomes state, the one the push goes on in at the jump's travel.

    A landing in contact is solved in the sticking state of its site; where that rest lies on the cone
    boundary and the push drives the force out of the cone, the continuation's first act, at the same
    travel, is the switch to sliding. A landing off the object (FREE) or in two-point contact keeps its label.
    """
    if snaps[k, S_LANDED] != FREE and snaps[k, S_LANDED] != TWO_POINT:
        snaps[k, S_LANDED] = state


@njit(cache=True)
def _give_up(info, message):
    info[I_ENDING] = END_JAMMED
    info[I_MESSAGE] = message
    return False


@njit(cache=True)
def snap(p, m, ref, x, path, contacts, snaps, info):
    """Jump where the equilibrium of state m[M_KIND] (x[X_SOL] at travel m[M_Y]) is lost; record it.

    Records the jump in snaps and the configuration after it (the one before
    is already the path's last row), and updates the march m (recorded steps,
    state, travel). Returns whether the push goes on from x[X_SOL] (the landed
    state, or the next touch after springing back to rest); otherwise info
    holds the ending.
    """
    nsnap = int(m[M_JUMPS])
    y = m[M_Y]
    if nsnap >= snaps.shape[0]:
        return _give_up(info, MSG_SNAP_LIMIT)
    m[M_JUMP_ROW] = m[M_JUMP_ROW] + 1.0 if y - m[M_LAST_JUMP] < CHATTER_TRAVEL else 0.0
    m[M_LAST_JUMP] = y
    if m[M_JUMP_ROW] >= CHATTER:
        return _give_up(info, MSG_SNAP_CYCLE)
    sol = x[X_SOL]
    trial = x[X_TRIAL]
    ending, message, landed, kind_on, y_on = _jump(int(m[M_KIND]), y, p, ref, x)
    if ending == END_JAMMED:
        return _give_up(info, message)
    snaps[nsnap, S_TRAVEL] = y
    snaps[nsnap, S_TH1_BEFORE] = sol[TH1]
    snaps[nsnap, S_TH2_BEFORE] = sol[TH2]
    snaps[nsnap, S_TH1_AFTER] = 0.0 if landed == FREE else trial[TH1]
    snaps[nsnap, S_TH2_AFTER] = 0.0 if landed == FREE else trial[TH2]
    snaps[nsnap, S_LANDED] = TWO_POINT if ending == END_TWO_POINT else landed
    m[M_JUMPS] = nsnap + 1
    n = int(m[M_N])
    if landed == FREE:
        # at rest clear of the object: the rest pose at this travel, then the next touch (if any)
        mid = x[X_MID]
        mid[:] = 0.0
        mid[PX] = math.nan
        mid[PY] = math.nan
        n = record(path, n, y, FREE, mid)
        m[M_KIND] = FREE
        if ending != END_GOES_ON:
            sol[:] = mid
        else:
            sol[:] = trial
            n = record(path, n, y_on, kind_on, sol)
            m[M_KIND] = kind_on
            m[M_Y] = y_on
    else:
        sol[:] = trial
        m[M_KIND] = landed
        if ending == END_TWO_POINT:
            two_point(landed, sol, y, p, contacts, info)
            message = MSG_TWO_POINT
        n = record(path, n, y, TWO_POINT if ending == END_TWO_POINT else landed, sol)
    m[M_N] = n
    if ending != END_GOES_ON:
        info[I_ENDING] = ending
        info[I_MESSAGE] = message
        return False
    return True
