"""The analytic close of one right finger on the fixed object (problem.md section 8.7).

The robot stands still; the actuator in series with each joint spring winds
the spring's rest angle so that both links get the grip torque G, and the
finger follows the vanishing-viscosity limit of the close's joint dynamics
``c thdot = tau + sum_k J_k^T f_k`` with equal damping c on both joints and
``tau = (G, G)`` (c only scales time, so the close is a path in joint space,
computed with c = 1):

- free: ``thdot = tau``, both joints turning inward at one rate;
- on one constraint (a contact, or a joint at its range end), active while the
  free motion would violate it: the finger moves along the constraint,
  ``thdot = tau + f_n g`` with ``g = Jn - mu sign(slip) Jt`` for a contact
  (friction opposing the slip of the finger's material point over the object)
  and ``g = Jn`` for a joint range, ``f_n >= 0`` fixed by ``Jn . thdot = 0``;
- link 1 sticking while joint 2 turns (link 1's contact loads joint 1 alone);
- at rest: ``-tau`` lies in the cone of the active constraints' generalized
  forces (a contact's two friction-cone edges ``Jn +- mu Jt``, a range end's
  ``Jn``). The object is fixed, so a sticking tip or link-2 contact cannot
  move: it sticks only where the whole finger rests, and the close ends there.

The constraints (contacts and range ends) and the modes are
:mod:`.close_modes`; this module marches: a step along the mode's velocity,
back onto the constraint it follows, cut back to a touch or to the start of
rest. Units and frame as in :mod:`.geometry`: angles [rad], lengths [l],
torques and forces per unit k2 (the close has no spring, so k1/k2 plays no
part); the object's centre is ``(xc, cy)``, cy = ``p[P_CY]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .close_modes import (  # noqa: F401  (the close's tables, for the readers of its records)
    C_BACK, C_FACE, C_FOLD, C_LINK1, C_LINK2, C_UPRIGHT, NC, NPC, P_A1_MAX, P_FOLD, P_GRIP, close_params,
    constraint_gap, constraint_rows, motion, rest_force,
)
from .tables import P_PHI1, P_PHI2

# --- How the close ends (out[O_CODE]) ---
CLOSE_REST, CLOSE_BLOCKED, CLOSE_ENDLESS = range(3)
# --- The close's end out (NO,): code, th1, th2, steps, touches, lift-offs, steps with two different motions,
# whether a motion was admissible too where the close came to rest (1/0); then per
# constraint k the slots O_F + 2 k (f_n) and O_F + 2 k + 1 (f_t) of the force that holds the finger at rest ---
O_CODE, O_TH1, O_TH2, O_STEPS, O_TOUCHES, O_LIFTS, O_AMBIGUOUS, O_REST_OR_MOVE = range(8)
O_F = 8
NO = O_F + 2 * NC

ACTIVE_GAP = 1e-9  # a constraint whose gap is below this is active [l or rad]
ENTER_GAP = 1e-11  # a step that takes an inactive gap below -ENTER_GAP is cut back to the touch [l or rad]
STEP = 1e-3  # joint-space length of a close step [rad]
BISECT = 40  # halvings of a step that locate a touch or the start of rest
MAX_STEPS = 100000  # steps before a close is declared endless
MAX_CORRECTION = 10 * STEP  # the largest move of one projection iteration back onto a constraint [rad]


@njit(cache=True)
def project(k, th1, th2, p, jac):
    """Move (th1, th2) back onto constraint k (gap 0) along the gap's gradient."""
    for _ in range(20):
        g = constraint_gap(k, th1, th2, p)
        if abs(g) <= ENTER_GAP * 0.01:
            break
        constraint_rows(k, th1, th2, p, jac)
        nn = jac[0] * jac[0] + jac[1] * jac[1]
        if nn < 1e-24:
            break
        # a contact near the base joint has a small gradient: no correction moves further than MAX_CORRECTION
        scale = min(1.0, MAX_CORRECTION / (abs(g) / math.sqrt(nn)))
        th1 -= scale * g * jac[0] / nn
        th2 -= scale * g * jac[1] / nn
    return th1, th2


@njit(cache=True)
def advance(th1, th2, u1, u2, h, k, p, jac):
    """A step of length h along the unit direction (u1, u2), back onto constraint k where k >= 0."""
    t1 = th1 + h * u1
    t2 = th2 + h * u2
    if k >= 0 and k != C_LINK1:  # link 1 holding keeps joint 1, and with it link 1's gap, where it is
        t1, t2 = project(k, t1, t2, p, jac)
    return t1, t2


@njit(cache=True)
def entered(active, th1, th2, p):
    """Whether an inactive constraint is entered at (th1, th2)."""
    for k in range(NC):
        if not active[k] and constraint_gap(k, th1, th2, p) < -ENTER_GAP:
            return True
    return False


@njit(cache=True)
def set_active(active, th1, th2, p):
    """Mark the constraints with a gap below ACTIVE_GAP; returns how many were not active before."""
    new = 0
    for k in range(NC):
        now = constraint_gap(k, th1, th2, p) < ACTIVE_GAP
        if now and not active[k]:
            new += 1
        active[k] = now
    return new


@njit(cache=True)
def step(th1, th2, u1, u2, k, active, p, jac, forces):
    """One close step from (th1, th2) along (u1, u2) on constraint k: cut back to a touch or to the start of
    rest where the full step meets one. Returns (th1, th2, cut)."""
    t1, t2 = advance(th1, th2, u1, u2, STEP, k, p, jac)
    probe = active.copy()
    set_active(probe, t1, t2, p)
    if not entered(active, t1, t2, p) and not rest_force(probe, t1, t2, p, jac, forces):
        return t1, t2, False
    lo = 0.0
    hi = STEP
    for _ in range(BISECT):
        mid = 0.5 * (lo + hi)
        t1, t2 = advance(th1, th2, u1, u2, mid, k, p, jac)
        probe[:] = active
        set_active(probe, t1, t2, p)
        if entered(active, t1, t2, p) or rest_force(probe, t1, t2, p, jac, forces):
            hi = mid
        else:
            lo = mid
    t1, t2 = advance(th1, th2, u1, u2, hi, k, p, jac)
    return t1, t2, True


@njit(cache=True)
def turn_point(th1, th2, u1, u2, k, active, p, jac):
    """Where a slide along constraint k from (th1, th2) in the unit direction (u1, u2) comes to a stop within one
    step: the motion there reverses (without friction the rest on a contact is a single point of the manifold,
    which no step meets). Returns (found, th1, th2): the point where the motion's component along (u1, u2)
    changes sign, located by bisection."""
    choice = np.zeros(2, dtype=np.int64)
    probe = active.copy()
    t1, t2 = advance(th1, th2, u1, u2, STEP, k, p, jac)
    set_active(probe, t1, t2, p)
    ok, v1, v2 = motion(probe, t1, t2, p, jac, choice)
    if not ok or v1 * u1 + v2 * u2 > 0.0:
        return False, th1, th2
    lo = 0.0
    hi = STEP
    for _ in range(BISECT):
        mid = 0.5 * (lo + hi)
        t1, t2 = advance(th1, th2, u1, u2, mid, k, p, jac)
        probe[:] = active
        set_active(probe, t1, t2, p)
        ok, v1, v2 = motion(probe, t1, t2, p, jac, choice)
        if ok and v1 * u1 + v2 * u2 > 0.0:
            lo = mid
        else:
            hi = mid
    t1, t2 = advance(th1, th2, u1, u2, lo, k, p, jac)
    return True, t1, t2


@njit(cache=True)
def touch_both(th1, th2, p, jac):
    """The configuration nearest (th1, th2) where both links touch the object (Newton on both gaps), or
    (th1, th2) where that fails to converge."""
    t1 = th1
    t2 = th2
    for _ in range(30):
        g1 = constraint_gap(C_LINK1, t1, t2, p)
        g2 = constraint_gap(C_LINK2, t1, t2, p)
        if abs(g1) <= ENTER_GAP * 0.01 and abs(g2) <= ENTER_GAP * 0.01:
            return t1, t2
        constraint_rows(C_LINK1, t1, t2, p, jac)
        a11 = jac[0]
        a12 = jac[1]
        constraint_rows(C_LINK2, t1, t2, p, jac)
        det = a11 * jac[1] - a12 * jac[0]
        if abs(det) < 1e-14:
            break
        d1 = (g1 * jac[1] - a12 * g2) / det
        d2 = (a11 * g2 - jac[0] * g1) / det
        if math.hypot(d1, d2) > MAX_CORRECTION:
            break
        t1 -= d1
        t2 -= d2
    return th1, th2


@njit(cache=True)
def start(th1, th2, p, jac):
    """The start of the close: a finger that the push left inside the object (an engine's soft contact) is
    moved out, onto both links' touch where both entered, else along each entered contact's gradient, and
    into the joints' ranges."""
    if constraint_gap(C_LINK1, th1, th2, p) < 0.0 and constraint_gap(C_LINK2, th1, th2, p) < 0.0:
        th1, th2 = touch_both(th1, th2, p, jac)
    for _ in range(10):
        for k in (C_LINK1, C_LINK2):
            if constraint_gap(k, th1, th2, p) < 0.0:
                th1, th2 = project(k, th1, th2, p, jac)
    # and inside the joints' ranges: where joint 1 was moved past one, link 2 alone moves out of the object
    low = -p[P_PHI1]
    high = p[P_A1_MAX] - p[P_PHI1]
    if th1 < low or th1 > high:
        th1 = min(max(th1, low), high)
        th2 = knee_out(th1, th2, p, jac)
    th2 = min(max(th2, -math.pi + p[P_FOLD] - p[P_PHI2]), math.pi - p[P_FOLD] - p[P_PHI2])
    return th1, th2


@njit(cache=True)
def knee_out(th1, th2, p, jac):
    """th2 where link 2 no longer enters the object, joint 1 held at th1 (Newton on link 2's gap in th2)."""
    for _ in range(20):
        g = constraint_gap(C_LINK2, th1, th2, p)
        if g >= -ENTER_GAP * 0.01:
            break
        constraint_rows(C_LINK2, th1, th2, p, jac)
        if abs(jac[1]) < 1e-12:
            break
        th2 -= max(-MAX_CORRECTION, min(MAX_CORRECTION, g / jac[1]))
    return th2


@njit(cache=True)
def close_finger(th1, th2, p, out, trace):
    """Close the right finger from deflections (th1, th2) [rad] to rest; fills out (NO,), trace (rows, 3):
    th1, th2 and the constraint moved along (-1 free) per step. Returns the code (CLOSE_*)."""
    jac = np.zeros(6)
    forces = np.zeros((NC, 2))
    active = np.zeros(NC, dtype=np.bool_)
    choice = np.zeros(2, dtype=np.int64)
    out[:] = 0.0
    th1, th2 = start(th1, th2, p, jac)
    set_active(active, th1, th2, p)
    code = CLOSE_ENDLESS
    n = 0
    while n < MAX_STEPS:
        if rest_force(active, th1, th2, p, jac, forces):
            code = CLOSE_REST
            # the contact problem may also admit a motion there (friction can wedge): rest is taken, and said
            ok, _, _ = motion(active, th1, th2, p, jac, choice)
            out[O_REST_OR_MOVE] = 1.0 if ok else 0.0
            break
        ok, v1, v2 = motion(active, th1, th2, p, jac, choice)
        if not ok:
            code = CLOSE_BLOCKED
            break
        if choice[1] > 1:
            out[O_AMBIGUOUS] += 1
        speed = math.hypot(v1, v2)
        before = active.copy()
        k = choice[0]
        th1, th2, cut = step(th1, th2, v1 / speed, v2 / speed, k, active, p, jac, forces)
        if not cut and k >= 0:
            # a slide that would turn back within the next step stops where it turns
            found, t1, t2 = turn_point(th1, th2, v1 / speed, v2 / speed, k, active, p, jac)
            if found:
                th1, th2 = t1, t2
        out[O_TOUCHES] += set_active(active, th1, th2, p)
        for k in range(C_LINK2 + 1):
            if before[k] and not active[k]:
                out[O_LIFTS] += 1
        if n < trace.shape[0]:
            trace[n, 0] = th1
            trace[n, 1] = th2
            trace[n, 2] = k
        n += 1
    out[O_CODE] = code
    out[O_TH1] = th1
    out[O_TH2] = th2
    out[O_STEPS] = n
    for k in range(NC):
        out[O_F + 2 * k] = forces[k, 0]
        out[O_F + 2 * k + 1] = forces[k, 1]
    return code
