"""The analytic close's constraints and modes (problem.md section 8.7): what one right finger can do where it is.

The constraints, each with a gap that is >= 0 where admissible and its rows
(Jn: the gap's gradient in joint space; Jt: the slip rate of the finger's
material point over the object; zero for a range end): ``C_LINK1``,
``C_LINK2`` (segments 1 and 2 against the circle, as in :mod:`.flow`),
``C_FACE`` (a1 >= 0, link 1 on the robot face), ``C_UPRIGHT`` (a1 <=
a1_max), ``C_FOLD`` (bend <= pi - fold) and ``C_BACK`` (bend >= -pi + fold).

- :func:`rest_force`: whether the active constraints hold the finger at rest
  against the grip torques ``tau = (G, G)``;
- :func:`motion`: else the velocity of the viscous close, ``thdot = tau +
  sum_k J_k^T f_k``: free, along one constraint (sliding on a contact, or
  along a range end), or joint 2 turning while link 1 sticks.

Units and frame as in :mod:`.geometry`: angles [rad], lengths [l], torques
and forces per unit k2; the object's centre is ``(xc, cy)``, cy = ``p[P_CY]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .flow import contact_jacobian
from .geometry import gap
from .tables import NP, P_CY, P_MU, P_PHI1, P_PHI2

# --- The close's parameter array: the push's p (NP,) and three slots more ---
# a joint speed below STILL x G is no motion, and a generator within STILL (its cross product with -tau as a share
# of both lengths) of -tau's direction holds it alone: the two agree, so a slide that stops is at rest there
STILL = 1e-10
P_GRIP, P_A1_MAX, P_FOLD = NP, NP + 1, NP + 2
NPC = NP + 3
# --- Constraints ---
C_LINK1, C_LINK2, C_FACE, C_UPRIGHT, C_FOLD, C_BACK = range(6)
NC = 6



@njit(cache=True)
def close_params(p, grip, a1_max, fold, cy):
    """The close's parameter array: the push's p, the grip torque G [k2 rad], joint 1's inward stop a1_max and
    joint 2's fold stop [rad], and the object's centre height cy [l]."""
    q = np.zeros(NPC)
    q[:NP] = p
    q[P_CY] = cy
    q[P_GRIP] = grip
    q[P_A1_MAX] = a1_max
    q[P_FOLD] = fold
    return q


@njit(cache=True)
def constraint_gap(k, th1, th2, p):
    """Constraint k's gap at (th1, th2): distance to the object minus r [l], or a joint's room to its stop [rad]."""
    if k == C_LINK1 or k == C_LINK2:
        g, _ = gap(k + 1, th1, th2, p)
        return g
    a1 = p[P_PHI1] + th1
    bend = p[P_PHI2] + th2
    if k == C_FACE:
        return a1
    if k == C_UPRIGHT:
        return p[P_A1_MAX] - a1
    if k == C_FOLD:
        return math.pi - p[P_FOLD] - bend
    return bend + math.pi - p[P_FOLD]


@njit(cache=True)
def constraint_rows(k, th1, th2, p, jac):
    """Fill jac (6,) with constraint k's Jn (2), Jt (2) and, for a contact, its point (2) (see flow)."""
    if k == C_LINK1 or k == C_LINK2:
        contact_jacobian(k + 1, th1, th2, p, jac)
        return
    jac[:] = 0.0
    if k == C_FACE:
        jac[0] = 1.0
    elif k == C_UPRIGHT:
        jac[0] = -1.0
    elif k == C_FOLD:
        jac[1] = -1.0
    else:
        jac[1] = 1.0


@njit(cache=True)
def generators(active, th1, th2, p, jac, gen, owner, sign):
    """The active constraints' generalized forces per unit f_n: a contact's two cone edges Jn +- mu Jt, a range
    end's Jn. Fills gen (2 NC, 2), owner (the constraint) and sign (the edge's f_t / f_n / mu); returns the count."""
    m = 0
    mu = p[P_MU]
    for k in range(NC):
        if not active[k]:
            continue
        constraint_rows(k, th1, th2, p, jac)
        edges = 2 if k <= C_LINK2 else 1
        for e in range(edges):
            s = 0.0 if edges == 1 else (1.0 if e == 0 else -1.0)
            gen[m, 0] = jac[0] + s * mu * jac[2]
            gen[m, 1] = jac[1] + s * mu * jac[3]
            owner[m] = k
            sign[m] = s
            m += 1
    return m


@njit(cache=True)
def rest_force(active, th1, th2, p, jac, forces):
    """Whether the active constraints hold the finger at rest against tau = (G, G), with forces (NC, 2) (f_n, f_t).

    -tau lies in the cone of the generators exactly when it is a nonnegative
    combination of one or two of them (the plane, Caratheodory); of those, the
    one of least total normal force is taken (the least-force vertex of the
    statically indeterminate case).
    """
    gen = np.zeros((2 * NC, 2))
    owner = np.zeros(2 * NC, dtype=np.int64)
    sign = np.zeros(2 * NC)
    m = generators(active, th1, th2, p, jac, gen, owner, sign)
    b1 = -p[P_GRIP]
    b2 = -p[P_GRIP]
    best = math.inf
    bi = -1
    bj = -1
    wi = 0.0
    wj = 0.0
    scale = STILL * math.hypot(b1, b2)
    for i in range(m):
        # one generator alone: parallel to -tau
        cross = gen[i, 0] * b2 - gen[i, 1] * b1
        dot = gen[i, 0] * b1 + gen[i, 1] * b2
        nn = gen[i, 0] ** 2 + gen[i, 1] ** 2
        if dot > 0.0 and abs(cross) <= scale * math.sqrt(nn) and dot / nn < best:
            best, bi, bj, wi, wj = dot / nn, i, -1, dot / nn, 0.0
        for j in range(i + 1, m):
            det = gen[i, 0] * gen[j, 1] - gen[j, 0] * gen[i, 1]
            if abs(det) < 1e-14:
                continue
            x = (b1 * gen[j, 1] - gen[j, 0] * b2) / det
            y = (gen[i, 0] * b2 - b1 * gen[i, 1]) / det
            if x >= -1e-12 and y >= -1e-12 and x + y < best:
                best, bi, bj, wi, wj = x + y, i, j, max(x, 0.0), max(y, 0.0)
    forces[:, :] = 0.0
    if bi < 0:
        return False
    mu = p[P_MU]
    forces[owner[bi], 0] += wi
    forces[owner[bi], 1] += wi * mu * sign[bi]
    if bj >= 0:
        forces[owner[bj], 0] += wj
        forces[owner[bj], 1] += wj * mu * sign[bj]
    return True


@njit(cache=True)
def admissible(active, th1, th2, p, jac, v1, v2, skip):
    """Whether the velocity (v1, v2) violates no active constraint but skip (Jn . v >= 0)."""
    for k in range(NC):
        if active[k] and k != skip:
            constraint_rows(k, th1, th2, p, jac)
            if jac[0] * v1 + jac[1] * v2 < -1e-12 * p[P_GRIP]:
                return False
    return True


@njit(cache=True)
def sliding(k, s, th1, th2, p, jac):
    """The velocity on constraint k with slip sign s (+1, -1; 0 for a range end): ok, v1, v2, f_n.

    ``v = tau + f_n g``, ``g = Jn - mu s Jt``, ``Jn . v = 0``; ok where f_n >= 0,
    the slip Jt . v has sign s and the finger moves.
    """
    constraint_rows(k, th1, th2, p, jac)
    g = p[P_GRIP]
    mu = p[P_MU] if k <= C_LINK2 else 0.0
    g1 = jac[0] - mu * s * jac[2]
    g2 = jac[1] - mu * s * jac[3]
    den = jac[0] * g1 + jac[1] * g2
    if abs(den) < 1e-14:
        return False, 0.0, 0.0, 0.0
    fn = -(jac[0] * g + jac[1] * g) / den
    v1 = g + fn * g1
    v2 = g + fn * g2
    slip = jac[2] * v1 + jac[3] * v2
    moving = math.hypot(v1, v2) > STILL * g
    ok = fn >= 0.0 and moving and (k > C_LINK2 or slip * s > 0.0)
    return ok, v1, v2, fn


@njit(cache=True)
def link1_holds(th1, th2, p, jac):
    """A contact on link 1 that sticks while joint 2 turns: ok, v1 = 0, v2 = G.

    Link 1's rows load joint 1 alone (Jn and Jt are parallel), so sticking
    there stops joint 1 and leaves joint 2 free: joint 1's equation
    ``G + f_n Jn1 + f_t Jt1 = 0`` has a solution in the cone where an edge
    ``Jn1 +- mu Jt1`` is negative.
    """
    constraint_rows(C_LINK1, th1, th2, p, jac)
    mu = p[P_MU]
    low = min(jac[0] + mu * jac[2], jac[0] - mu * jac[2])
    return low < 0.0, 0.0, p[P_GRIP]


@njit(cache=True)
def _take(choice, k, ok, v1, v2, b):
    """Record an admissible mode k with velocity (v1, v2): the first is taken (into b), a later one with another
    velocity counts as a second motion (choice[1])."""
    if not ok:
        return
    if choice[0] == -2:
        choice[0] = k
        choice[1] = 1
        b[0] = v1
        b[1] = v2
    elif math.hypot(v1 - b[0], v2 - b[1]) > 1e-9 * math.hypot(b[0], b[1]):
        choice[1] += 1


@njit(cache=True)
def motion(active, th1, th2, p, jac, choice):
    """The close's velocity where the finger is not at rest: ok, v1, v2 and the constraint it moves along
    (choice[0], -1 free; choice[1]: how many different motions were admissible).

    Free where no active constraint is entered; else one active constraint
    followed (sliding either way, along a range end, or link 1 sticking) with
    the others not entered. Of several admissible modes the first in this
    order is taken (the count of different velocities is reported).
    """
    g = p[P_GRIP]
    choice[0] = -2
    choice[1] = 0
    b = np.zeros(2)
    _take(choice, -1, admissible(active, th1, th2, p, jac, g, g, -1), g, g, b)
    for k in range(NC):
        if not active[k]:
            continue
        if k == C_LINK1:
            ok, v1, v2 = link1_holds(th1, th2, p, jac)
            _take(choice, k, ok and admissible(active, th1, th2, p, jac, v1, v2, k), v1, v2, b)
        for s in (1.0, -1.0):
            if k > C_LINK2 and s < 0.0:
                continue
            ok, v1, v2, _ = sliding(k, s if k <= C_LINK2 else 0.0, th1, th2, p, jac)
            _take(choice, k, ok and admissible(active, th1, th2, p, jac, v1, v2, k), v1, v2, b)
    return choice[0] != -2, b[0], b[1]
