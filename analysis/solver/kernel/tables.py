"""The kernel's slot and code tables: every integer code and every named slot of its arrays.

The compiled kernel passes numbers in float arrays with named slots and
reports what happened as integer codes; both are defined here, once, and
nowhere else. The contact states, sites and endings are the shared codes of
:mod:`compliant_grasp.models.codes` (a test checks they are equal).

Units: lengths in link lengths [l], angles in radians, forces per unit k2.
"""

from __future__ import annotations

import math

import numpy as np

# --- Shared codes (models.codes) ---
# Contact states: the order of models.outcomes.ContactState.
FREE, TIP_STICK, TIP_SLIDE, LINK2_ROLL, LINK2_SLIDE, LINK1_ROLL, LINK1_SLIDE, ACTUATE, TWO_POINT = range(9)
# Endings: the order of models.results.Ending, then an internal error.
END_TWO_POINT, END_DEFLECTION_LIMIT, END_RELEASED, END_JAMMED, END_NO_CONTACT, END_ERROR = range(6)
END_GOES_ON = -1  # a jump's verdict where the push goes on (no ending)
# Contact sites: the order of models.outcomes.ContactSite; then the base, a touch of the descending object
# at the finger's base (geometry.first_touch only: the object is then on the robot face).
SITE_LINK1, SITE_LINK2, SITE_TIP, SITE_NONE, SITE_BASE = range(5)

# --- Why a push ended (index into solver.MESSAGES) ---
(MSG_NONE, MSG_TWO_POINT, MSG_A1_ZERO, MSG_A1_PI, MSG_FACE, MSG_FACE_AT_CONTACT, MSG_FN_ZERO, MSG_PASSED,
 MSG_NO_CONTINUATION, MSG_CHATTER, MSG_NO_CONTACT, MSG_FACE_FIRST, MSG_STEP_LIMIT, MSG_ACTUATED,
 MSG_REVERSAL, MSG_SNAP_BLOCKED, MSG_SNAP_ENDLESS, MSG_SNAP_CYCLE, MSG_SNAP_CLEAR, MSG_SNAP_AT_REST,
 MSG_SNAP_LIMIT, MSG_SNAP_STRAIGHT, MSG_SNAP_KNEE) = range(23)

# --- Events of a contact state (states.violation), checked in this order ---
(EV_NONE, EV_A1_ZERO, EV_A1_PI, EV_SECOND, EV_FN, EV_PASSED, EV_TIP_TO_LINK2, EV_LINK2_TO_TIP, EV_LINK2_KNEE,
 EV_LINK1_KNEE, EV_CONE, EV_SLIP, EV_NO_SOLUTION) = range(13)
# and the continuation's own: the object reached the robot face; the push ran out of steps
EV_FACE, EV_STEP_LIMIT = 13, 14

# --- Parameter array p (NP,): the push's numbers, one convention for every kernel function ---
# design phi1, phi2 [rad], kr = k1/k2; object r, xc [l]; mu; the centre height at first contact yc0 [l];
# link-1 policy 'actuate' (1/0), jam rule 'snap' (1/0); the step limits h_max [l], dth_max [rad];
# the object's centre height while the travel is frozen for a jump, cy [l].
P_PHI1, P_PHI2, P_KR, P_R, P_XC, P_MU, P_YC0, P_ACTUATE, P_SNAP, P_H_MAX, P_DTH_MAX, P_CY = range(12)
NP = 12

# --- State references ref (NREF,): tip stick offset d0 = T - C, rolling start (s0, a0), friction sign,
# IK branch, and the travel up to which a stick entered at a slip reversal skips the cone test ---
R_D0X, R_D0Y, R_S0, R_A0, R_SIGMA, R_BRANCH, R_GRACE = range(7)
NREF = 7

# --- Solution record (NSOL,): q, th1, th2, a1, a2, fn, ft, aux (b or s), slip coordinate, px, py, residual ---
Q, TH1, TH2, A1, A2, FN, FT, AUX, SLIPC, PX, PY, RES = range(12)
NSOL = 12
# The continuation's solution rows x (NX, NSOL): the current solution, the step tried, a bisection
# midpoint, and scratch for finite differences.
X_SOL, X_TRIAL, X_MID, X_WORK = range(4)
NX = 4

# --- The march m (NM,): the continuation's running values ---
# travel y, step h, state, recorded steps n, the previous step's q, th1, th2 and travel (-1: no predictor),
# the face's travel, the last state switch's travel, switches in a row within CHATTER_TRAVEL, switches,
# steps tried, jumps, the last jump's travel, jumps in a row within CHATTER_TRAVEL, the far end of the
# last located event's interval [l].
(M_Y, M_H, M_KIND, M_N, M_Q_PREV, M_TH1_PREV, M_TH2_PREV, M_Y_PREV, M_Y_FACE, M_LAST_SWITCH, M_CHATTER,
 M_SWITCHES, M_TRIED, M_JUMPS, M_LAST_JUMP, M_JUMP_ROW, M_HI) = range(17)
NM = 17

# --- The path record path (nmax, NPATH): one row a step ---
PATH_Y, PATH_TH1, PATH_TH2, PATH_STATE, PATH_PX, PATH_PY, PATH_FN, PATH_FT = range(8)
NPATH = 8
# Final contacts contacts (2, NCONTACT): site, x, y, beta [rad].
C_SITE, C_X, C_Y, C_BETA = range(4)
NCONTACT = 4
# Jumps snaps (smax, NSNAP): travel [l], th1, th2 before, th1, th2 after [rad], landed state.
S_TRAVEL, S_TH1_BEFORE, S_TH2_BEFORE, S_TH1_AFTER, S_TH2_AFTER, S_LANDED = range(6)
NSNAP = 6
# The push's summary info (NINFO,): ending, first-contact site, yc0, number of final contacts, message,
# travel, state switches, steps tried, number of jumps.
I_ENDING, I_SITE, I_YC0, I_NCONTACTS, I_MESSAGE, I_TRAVEL, I_SWITCHES, I_TRIED, I_SNAPS = range(9)
NINFO = 9

# --- The jump's flow (flow.flow) ---
# How a jump ends (out[J_CODE]).
JUMP_REST_FREE, JUMP_LANDED, JUMP_TWO_POINT, JUMP_A1_ZERO, JUMP_A1_PI, JUMP_BLOCKED, JUMP_ENDLESS = range(7)
JUMP_GOES_ON = -1  # flow._land: no rest at a touch, the flow slides on
# Flow modes, as recorded in the trace: free, or in contact on segment 1 (link 1) or 2 (link 2).
MODE_FREE, MODE_SEG1, MODE_SEG2 = range(3)
# The flow's end out (NJ,): code, th1, th2, contact segment (0 none), parameter t along it, f_n, f_t,
# trace length.
J_CODE, J_TH1, J_TH2, J_SEG, J_T, J_FN, J_FT, J_NTRACE = range(8)
NJ = 8
# What a sliding step of the flow meets (flow.slide_step): nothing; the flow stops (lam d <= 0);
# f_n < 0; a second contact; a1 < 0; a1 > pi; the contact at the knee; off the contact manifold.
(SLIDE_ON, SLIDE_STOPS, SLIDE_LIFTS, SLIDE_SECOND, SLIDE_A1_ZERO, SLIDE_A1_PI, SLIDE_KNEE,
 SLIDE_OFF) = range(8)


def params(phi1: float, phi2: float, kr: float, r: float, xc: float, mu: float, actuate: bool = False,
           snap: bool = True, h_max: float = 0.01, dth_max: float = math.radians(1.0)) -> np.ndarray:
    """The parameter array p of one push (yc0 and cy unset, NaN: the push sets yc0, a jump cy)."""
    p = np.full(NP, math.nan)
    p[P_PHI1] = phi1
    p[P_PHI2] = phi2
    p[P_KR] = kr
    p[P_R] = r
    p[P_XC] = xc
    p[P_MU] = mu
    p[P_ACTUATE] = 1.0 if actuate else 0.0
    p[P_SNAP] = 1.0 if snap else 0.0
    p[P_H_MAX] = h_max
    p[P_DTH_MAX] = dth_max
    return p


__all__ = [name for name in dir() if name.isupper()] + ["params"]
