"""One control step's decision for every running push, compiled: classify, update, record, end.

The driver's rules (see :mod:`sim.driver`) applied row by row over the bound
batch arrays, so that a control step costs microseconds of Python whatever
the number of simulations: first contact (and, with ``actuate``, stopping the
base), the per-push memory (last contact, which links have pressed), the
joint-2 motor ramp, the endings, the engine-health errors, and the path
points. Python sees only the pushes that end.

Every compiled function, and every constant they read, lives in this one
file: numba's on-disk cache checks only the source file of the function it
caches, so a kernel calling into another file keeps running the old callee
after that file is edited.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# a link-2 contact is at the tip (the capsule's end cap) when its point on the line
# model lies within TIP_TOL [l] of the link's end. The sensors are one substep older
# than qpos, so a test on the normal's lean (n . u2 > 0) misreads a side contact of a
# fast-turning link (actuate) as a tip contact; positions lag by only ~1e-4 l.
TIP_TOL = 1e-3
# a contact slides when its friction uses this fraction of the cone, else it sticks (rolls)
SLIDE_FRACTION = 0.99

# push phases
APPROACH, PUSH, ACTUATE, DONE = 0, 1, 2, 3
# endings: the values of models.codes.EndingCode
TWO_POINT, DEFLECTION_LIMIT, RELEASED, JAMMED, NO_CONTACT = 0, 1, 2, 3, 4
# why a push ended, one code per ending message: values of endings.EngineEnding, whose table
# endings.ENDING_MESSAGES gives each code's ending and text. MSG_PRESSED_AT_BASE and
# MSG_NEVER_TOUCHES are set by the driver (the rule of models.face; the geometry of the
# approach), never here.
(MSG_TWO_POINT, MSG_A1_LIMIT, MSG_FACE, MSG_PRESSED_AT_BASE, MSG_LOST, MSG_PASSED, MSG_CLOSED_PAST, MSG_DRIVE_JAM,
 MSG_MOTOR_JAM, MSG_FACE_FIRST, MSG_NEVER_TOUCHES) = range(11)
# engine-health errors, indices into ERRORS (the first that applies is reported)
NON_FINITE, WARNING, PENETRATION, JOINT_SPEED, TRAVEL_LIMIT, TIME_LIMIT = 0, 1, 2, 3, 4, 5
ERRORS = ("non-finite state", "MuJoCo warning", "penetration beyond penetration_tol={pen:g} l",
          "a finger joint beyond max_joint_speed={speed:g} rad/s (unstable)", "travel limit reached",
          "time limit reached: the push stopped advancing without jamming")
# first-contact sites: the values of models.codes.SiteCode
SITE_LINK1, SITE_LINK2, SITE_TIP = 0, 1, 2
# ContactState codes: the values of models.codes.StateCode (tests/test_codes.py checks them)
_FREE, _TIP_STICK, _TIP_SLIDE, _LINK2_ROLL, _LINK2_SLIDE, _LINK1_ROLL, _LINK1_SLIDE, _ACTUATE, _TWO_POINT = range(9)
# rows of the per-slot arrays
PHI1, PHI2, K2, R, X, Y0, MU, SPEED, TRAVEL_LIMIT, ACTUATES, TIME_LIMIT_S = range(11)  # push: the push's constants
PUSH_SIZE = 11
# a side contact is on a link's outer side when the object's centre lies more than
# 120 deg round from the link's inner normal (for a side contact it is 0 or 180 deg)
OUTER_COS = -0.5
# mem: float memory. CY: the object's centre height (scratch); LEVER_REF: the link-1 contact's
# distance from the base joint [l] at the last path point with link 1 alone touching (or at
# first contact), NaN before; SNAP_Y, SNAP_TH1, SNAP_TH2: travel [l] and deflections [rad]
# where the open snap started; SETTLE_T: when its settling window began [s] (NaN: not settling),
# SETTLE_N and SETTLE_FN1..FT2: the window's control steps and its summed link-1, link-2 forces
Y_FIRST, LAST_TOUCH, T_ACT, CY, LEVER_REF, SNAP_Y, SNAP_TH1, SNAP_TH2 = range(8)
SETTLE_T, SETTLE_N, SETTLE_FN1, SETTLE_FN2, SETTLE_FT1, SETTLE_FT2 = range(8, 14)
MEM_SIZE = 14
# flags: integer memory. WHY: the ending's MSG_* code (-1 while running); SNAPPING: 1 while a snap is open
PHASE, PRESSED1, PRESSED2, AGE, PATH_EVERY, SITE, OUTCOME, WHY, SNAPPING = range(9)
FLAGS_SIZE = 9
# OUTCOME: -1 while running, then the ending, or ERROR_BASE + the error
ERROR_BASE = 10
# final[:, k]: travel, th1, th2, touch1, p1x, p1y, beta1, touch2, tip, p2x, p2y, beta2, the object's
# centre height [l], LEVER_REF at the end
FINAL_SIZE = 14
# snaps[:, m, k]: travel, th1_before, th2_before, th1_after, th2_after, landed (a state code), settled travel
SNAP_SIZE = 7
# A snap (problem.md section 7.6) opens when a finger joint turns faster than SNAP_RATE_FACTOR times the
# push speed [rad/s per l/s, i.e. rad per l of travel] while the contact is released or slipping. A
# quasi-static push turns a joint by about travel / lever, a few rad per l; the finger's own relaxation
# (critically damped at 1/sqrt(joint_inertia) = 20 rad/s per rad at the defaults) turns a joint that is a
# tenth of a radian off equilibrium at about 2 rad/s, 20 times the 0.1 l/s push: the factor separates them.
SNAP_RATE_FACTOR = 20.0
# It closes once the finger has settled: both joint rates at most SETTLE_RATE_FACTOR x the push speed (the
# push's own scale, a contact levered half a link or more from its joint) at every control step for
# SETTLE_TIME_CONSTANTS relaxation time constants sqrt(joint_inertia) (limits[5]); its landed state is read
# from the forces averaged over that window: the capsule's contact bounces (pressed, then in the band unpressed).
SETTLE_RATE_FACTOR = 2.0
SETTLE_TIME_CONSTANTS = 2.0
# a snap is recorded only where a joint moved SNAP_MIN_JUMP [rad] (3 deg) or more: the contact's sub-1e-3 l
# bounces turn the joints by milliradians, a push's last stretch into a joint fast but by less than this
SNAP_MIN_JUMP = 0.05


def smallest_seen_jump(push_speed: float, joint_inertia: float) -> float:
    """The smallest jump [rad] whose relaxation opens a snap: a critically damped joint released x0 off
    equilibrium peaks at x0 / (e sqrt(joint_inertia)) rad/s, which must exceed SNAP_RATE_FACTOR x push_speed."""
    return math.e * SNAP_RATE_FACTOR * push_speed * math.sqrt(joint_inertia)


@numba.njit(cache=True)
def _state_code(t1, t2, tip, fn1, fn2, ft1, ft2, mu, acting):
    if t1 and t2:
        return _TWO_POINT
    if acting:
        return _ACTUATE
    if t2:
        slide = abs(ft2) >= SLIDE_FRACTION * mu * fn2
        if tip:
            return _TIP_SLIDE if slide else _TIP_STICK
        return _LINK2_SLIDE if slide else _LINK2_ROLL
    if t1:
        return _LINK1_SLIDE if abs(ft1) >= SLIDE_FRACTION * mu * fn1 else _LINK1_ROLL
    return _FREE


@numba.njit(cache=True)
def _finite(row):
    for v in row:
        if not math.isfinite(v):
            return False
    return True


@numba.njit(cache=True)
def _warned(counters):
    for k in range(counters.shape[0]):
        if counters[k, 0] > 0:
            return True
    return False


@numba.njit(cache=True)
def _passed_outside(t1, t2, tip, beta1, beta2, a1, a2):
    """The object has passed the finger on the outside (problem.md section 2: released).

    A side contact on a link's outer side (a capsule has one; the line model
    cannot touch there), or a tip contact more than 90 deg round the object
    away from the finger or beyond link 2's outer side (the analytic solver's
    test of the same event).
    """
    if t1 and math.cos(beta1 - a1) < OUTER_COS:
        return True
    if t2 and not tip and math.cos(beta2 - a2) < OUTER_COS:
        return True
    return t2 and tip and (beta2 < -0.5 * math.pi or beta2 < a2 - math.pi)


@numba.njit(cache=True)
def decide(ids, sd, q, qv, ctrl, time, warning, lay, limits, push, mem, flags, path, npath, final, ended, snaps,
           nsnaps):
    """Advance the pushes in rows ids by one control step; return how many ended (their rows: ended[:k]).

    sd, q, qv, ctrl, time: the batch's bound sensordata, qpos, qvel, ctrl (written:
        the base stops on an actuate link-1 contact, the joint-2 motor ramps), time.
    warning: the batch's (nsim, mjNWARNING, 2) warning counters (a row with any count is an error).
    lay: int64 (link1, link2, face, j1_q, j2_q, base_q, drive_force, base_u, motor_u).
    limits: (limit_tol, jam_force, penetration_tol, release_travel, max_joint_speed, settle_time).
    push, mem, flags: the per-slot rows named above (mem and flags are updated).
    path: (nsim, rows, 8) path points (travel, th1, th2, state, px, py, fn, ft); npath: their count.
    final: (nsim, FINAL_SIZE), written for the pushes that end.
    snaps: (nsim, rows, SNAP_SIZE) the pushes' snaps (see SNAP_RATE_FACTOR); nsnaps: their count.
    A path point is also recorded where a snap starts and where it ends.
    """
    link1, link2, face, j1, j2, base_q, drive, base_u, motor_u = (lay[0], lay[1], lay[2], lay[3], lay[4], lay[5],
                                                                  lay[6], lay[7], lay[8])
    limit_tol, jam_force, pen_tol, release_travel, max_speed = limits[0], limits[1], limits[2], limits[3], limits[4]
    settle = limits[5]
    n = ids.size
    for j in range(n):
        i = ids[j]
        flags[AGE, i] += 1
        mem[CY, i] = push[Y0, i] - q[i, base_q]
    cf = np.empty((5, n), dtype=np.bool_)
    cv = np.empty((2, n, 2))
    cval = np.empty((9, n))
    classify_rows(ids, sd, q, link1, link2, j1, j2, push[PHI1], push[PHI2], push[X], mem[CY], push[R], push[K2],
                  TIP_TOL, cf, cv, cval)
    k = 0
    for j in range(n):
        i = ids[j]
        t1, t2, tip, pr1, pr2 = cf[0, j], cf[1, j], cf[2, j], cf[3, j], cf[4, j]
        beta1, beta2, fn1, fn2, ft1, ft2 = cval[0, j], cval[1, j], cval[2, j], cval[3, j], cval[4, j], cval[5, j]
        pen, a1, a2 = cval[6, j], cval[7, j], cval[8, j]
        y = q[i, base_q]
        on_face = sd[i, face] > 0
        touch = t1 or t2
        ph = flags[PHASE, i]
        # first contact (a link actually on the object, not just inside the margin band): the
        # push starts; with 'actuate', a link-1 first contact stops the base
        if ph == APPROACH and (pr1 or pr2):
            mem[Y_FIRST, i] = y
            if pr1 and not t2:
                mem[LEVER_REF, i] = math.hypot(cv[0, j, 0], cv[0, j, 1])
            site = SITE_LINK1 if pr1 and not pr2 else (SITE_TIP if tip else SITE_LINK2)
            flags[SITE, i] = site
            ph = PUSH
            if push[ACTUATES, i] > 0 and site == SITE_LINK1:
                ph = ACTUATE
                mem[T_ACT, i] = time[i]
                ctrl[i, base_u] = 0.0
            flags[PHASE, i] = ph
        if touch:
            mem[LAST_TOUCH, i] = y
        if pr1:
            flags[PRESSED1, i] = 1
        if pr2:
            flags[PRESSED2, i] = 1
        acting = ph == ACTUATE
        if acting:
            ctrl[i, motor_u] = push[K2, i] * push[SPEED, i] * (time[i] - mem[T_ACT, i])
        pushing = ph == PUSH
        started = pushing or acting
        travel = y - mem[Y_FIRST, i]

        # endings, the later overriding the earlier: two-point contact needs both links in the
        # touch band, each having pressed on the object at least once (the band bridges
        # lift-off; it must not anticipate an arrival)
        ending = why = -1
        if ph == APPROACH and (on_face or mem[CY, i] - push[R, i] <= 0):
            ending, why = NO_CONTACT, MSG_FACE_FIRST
        if started and not touch and y - mem[LAST_TOUCH, i] > release_travel:
            ending, why = RELEASED, MSG_LOST
        if acting and a2 - a1 >= math.pi:
            ending, why = RELEASED, MSG_CLOSED_PAST
        if pushing and abs(sd[i, drive]) >= (1 - 1e-9) * jam_force:
            ending, why = JAMMED, MSG_DRIVE_JAM
        if acting and ctrl[i, motor_u] > jam_force:
            ending, why = JAMMED, MSG_MOTOR_JAM
        if pushing and on_face:
            ending, why = DEFLECTION_LIMIT, MSG_FACE
        if pushing and a1 <= limit_tol:
            ending, why = DEFLECTION_LIMIT, MSG_A1_LIMIT
        if started and t1 and t2 and flags[PRESSED1, i] and flags[PRESSED2, i]:
            ending, why = TWO_POINT, MSG_TWO_POINT
        if started and _passed_outside(t1, t2, tip, beta1, beta2, a1, a2):
            ending, why = RELEASED, MSG_PASSED

        error = -1
        if time[i] > push[TIME_LIMIT_S, i]:
            error = TIME_LIMIT
        if started and travel > push[TRAVEL_LIMIT, i]:
            error = TRAVEL_LIMIT
        if abs(qv[i, j1]) > max_speed or abs(qv[i, j2]) > max_speed:
            error = JOINT_SPEED
        if pen > pen_tol:
            error = PENETRATION
        if _warned(warning[i]):
            error = WARNING
        if not (_finite(q[i]) and _finite(qv[i]) and _finite(sd[i])):
            error = NON_FINITE

        state = _state_code(t1, t2, tip, fn1, fn2, ft1, ft2, push[MU, i], acting)
        snap_edge = False
        if error < 0:
            snap_edge = _snap_step(i, pushing, ending >= 0, travel, time[i], settle, q[i, j1], q[i, j2],
                                   qv[i, j1], qv[i, j2], push[SPEED, i], push[MU, i], state, tip, cval[:, j],
                                   mem, flags, snaps, nsnaps)
        lever_ref = mem[LEVER_REF, i]
        if error < 0 and started and (flags[AGE, i] % flags[PATH_EVERY, i] == 0 or ending >= 0 or snap_edge):
            m = npath[i]
            if t1 and not t2:
                mem[LEVER_REF, i] = math.hypot(cv[0, j, 0], cv[0, j, 1])
            if m < path.shape[1]:
                two = t2
                path[i, m, 0] = travel
                path[i, m, 1] = q[i, j1]
                path[i, m, 2] = q[i, j2]
                path[i, m, 3] = state
                path[i, m, 4] = cv[1, j, 0] if two else cv[0, j, 0]
                path[i, m, 5] = cv[1, j, 1] if two else cv[0, j, 1]
                path[i, m, 6] = fn2 if two else fn1
                path[i, m, 7] = ft2 if two else ft1
                npath[i] = m + 1
        if error >= 0 or ending >= 0:
            flags[PHASE, i] = DONE
            flags[OUTCOME, i] = ERROR_BASE + error if error >= 0 else ending
            flags[WHY, i] = why
            final[i, 0], final[i, 1], final[i, 2] = travel, q[i, j1], q[i, j2]
            final[i, 3], final[i, 4], final[i, 5], final[i, 6] = t1, cv[0, j, 0], cv[0, j, 1], beta1
            final[i, 7], final[i, 8], final[i, 9], final[i, 10], final[i, 11] = t2, tip, cv[1, j, 0], cv[1, j, 1], beta2
            final[i, 12], final[i, 13] = mem[CY, i], lever_ref
            ended[k] = i
            k += 1
    return k


@numba.njit(cache=True)
def _snap_step(i, pushing, ends, travel, now, settle, th1, th2, w1, w2, speed, mu, state, tip, val, mem, flags, snaps,
               nsnaps):
    """Open or close push i's snap at this control step; True where one opened or closed (a path point).

    Opens while pushing when a joint rate |w| [rad/s] exceeds SNAP_RATE_FACTOR x speed with the contact
    released or slipping (FREE or a slide); closes unrecorded where the rates fall back below that before a
    joint moved SNAP_MIN_JUMP (a bounce), else once the finger has settled (see SETTLE_RATE_FACTOR; settle:
    the window [s]) or the push ends. Recorded if a joint moved SNAP_MIN_JUMP or more: (travel and
    th at the opening, th at the closing, the state of the window's mean forces, the closing travel).
    val: this step's (beta1, beta2, fn1, fn2, ft1, ft2, ...) as classify_rows gives them.
    """
    rate = max(abs(w1), abs(w2))
    if flags[SNAPPING, i] == 0:
        loose = state == _FREE or state == _TIP_SLIDE or state == _LINK2_SLIDE or state == _LINK1_SLIDE
        if pushing and rate > SNAP_RATE_FACTOR * speed and loose and not ends:
            flags[SNAPPING, i] = 1
            mem[SNAP_Y, i], mem[SNAP_TH1, i], mem[SNAP_TH2, i] = travel, th1, th2
            mem[SETTLE_T, i] = math.nan
            return True
        return False
    moved = max(abs(th1 - mem[SNAP_TH1, i]), abs(th2 - mem[SNAP_TH2, i]))
    if rate <= SNAP_RATE_FACTOR * speed and moved < SNAP_MIN_JUMP and not ends:
        flags[SNAPPING, i] = 0  # a bounce, over before the joints moved SNAP_MIN_JUMP: no snap
        return True
    if rate > SETTLE_RATE_FACTOR * speed:
        mem[SETTLE_T, i] = math.nan
    else:
        if math.isnan(mem[SETTLE_T, i]):
            mem[SETTLE_T, i] = now
            mem[SETTLE_N:SETTLE_FT2 + 1, i] = 0.0
        mem[SETTLE_N, i] += 1.0
        for k in range(4):
            mem[SETTLE_FN1 + k, i] += val[2 + k]
        if now - mem[SETTLE_T, i] >= settle:
            n = mem[SETTLE_N, i]
            fn1, fn2 = mem[SETTLE_FN1, i] / n, mem[SETTLE_FN2, i] / n
            ft1, ft2 = mem[SETTLE_FT1, i] / n, mem[SETTLE_FT2, i] / n
            state = _state_code(fn1 > 0.0, fn2 > 0.0, tip, fn1, fn2, ft1, ft2, mu, False)
            ends = True
    if not ends:
        return False
    flags[SNAPPING, i] = 0
    m = nsnaps[i]
    if moved >= SNAP_MIN_JUMP and m < snaps.shape[1]:
        snaps[i, m, 0], snaps[i, m, 1], snaps[i, m, 2] = mem[SNAP_Y, i], mem[SNAP_TH1, i], mem[SNAP_TH2, i]
        snaps[i, m, 3], snaps[i, m, 4], snaps[i, m, 5], snaps[i, m, 6] = th1, th2, state, travel
        nsnaps[i] = m + 1
    return True


@numba.njit(cache=True)
def _one_contact_at_the_knee(j, a1, a2, dist1, dist2, tip_tol, flags, vec, val):
    """Entry j's two contacts become one where the line model cannot touch both links at once.

    - A convex knee: when link 2 turns outward from link 1 (a2 <= a1: a straight
      finger, or one bent back past straight) the finger's side facing the
      object is convex, and a circle touches a convex outline at one point.
    - A contact at the knee itself (within tip_tol of it, on either link): a
      circle through the knee cannot touch either link's line anywhere else
      without crossing it, so the other contact is not a second one.
    problem.md section 2 needs "a second contact on the other link" for two-point
    contact. The capsules still report two contacts in both cases while the
    object rolls over the knee (both end caps, or one link's end cap with the
    other's side inside the touch band). The contact kept is the nearer one
    (link 1 on a tie, as the line model's first contact at a straight knee,
    :func:`models.approach.first_contact`), with both forces.
    """
    c1, s1, c2, s2 = np.cos(a1), np.sin(a1), np.cos(a2), np.sin(a2)
    along1 = vec[0, j, 0] * c1 + vec[0, j, 1] * s1
    along2 = (vec[1, j, 0] - c1) * c2 + (vec[1, j, 1] - s1) * s2
    at_knee = along1 >= 1.0 - tip_tol or along2 <= tip_tol
    if a2 > a1 and not at_knee:
        return
    keep, drop = (0, 1) if dist1 <= dist2 else (1, 0)
    val[2 + keep, j] += val[2 + drop, j]
    val[4 + keep, j] += val[4 + drop, j]
    flags[3 + keep, j] = flags[3, j] or flags[4, j]
    flags[drop, j] = flags[3 + drop, j] = False
    vec[drop, j, 0] = vec[drop, j, 1] = np.nan
    val[drop, j] = np.nan
    val[2 + drop, j] = val[4 + drop, j] = 0.0


@numba.njit(cache=True)
def classify_rows(ids, sd, q, link1, link2, j1, j2, phi1, phi2, cx, cy, r, k2, tip_tol, flags, vec, val):
    """The per-row arithmetic of classify, compiled, for the simulations ids.

    Inputs are per simulation (row ids[j]); outputs per entry j: flags (touch1,
    touch2, tip, pressed1, pressed2), vec (p1, p2), val (beta1, beta2, fn1, fn2,
    ft1, ft2, pen, a1, a2). A contact sensor block is (found, force(3), dist,
    pos(3), normal(3), tangent(3)).
    """
    for j in range(ids.size):
        i = ids[j]
        a1 = phi1[i] + q[i, j1]
        a2 = a1 + phi2[i] + q[i, j2]
        val[7, j], val[8, j] = a1, a2
        ox, oy = cx[i], cy[i]
        deepest = dist1 = dist2 = 0.0
        for k in range(2):
            adr = link1 if k == 0 else link2
            touch = sd[i, adr] > 0
            flags[k, j] = touch
            if not touch:
                vec[k, j, 0] = vec[k, j, 1] = np.nan
                val[k, j] = np.nan
                val[2 + k, j] = val[4 + k, j] = 0.0
                flags[3 + k, j] = False
                continue
            f1, f2 = sd[i, adr + 2], sd[i, adr + 3]
            n0, n1, n2 = sd[i, adr + 8], sd[i, adr + 9], sd[i, adr + 10]
            s0, s1, s2 = sd[i, adr + 11], sd[i, adr + 12], sd[i, adr + 13]
            # second tangent = normal x first tangent; the sensor force acts on the
            # object (geom2), the finger feels its opposite
            u0, u1 = n1 * s2 - n2 * s1, n2 * s0 - n0 * s2
            fx, fy = -(f1 * s0 + f2 * u0), -(f1 * s1 + f2 * u1)
            px, py = ox - r[i] * n0, oy - r[i] * n1
            vec[k, j, 0], vec[k, j, 1] = px, py
            val[k, j] = np.arctan2(px - ox, -(py - oy))
            val[2 + k, j] = sd[i, adr + 1] / k2[i]
            # t = rot90 of the normal from the object's centre to the contact (-n): the analytic
            # solver's tangent; along a link it is the link's direction, base to tip
            val[4 + k, j] = (fx * n1 - fy * n0) / k2[i]
            dist = sd[i, adr + 4]
            if k == 0:
                dist1 = dist
            else:
                dist2 = dist
            flags[3 + k, j] = dist <= 0.0
            deepest = max(deepest, -dist)
        val[6, j] = deepest
        if flags[0, j] and flags[1, j]:
            _one_contact_at_the_knee(j, a1, a2, dist1, dist2, tip_tol, flags, vec, val)
        # the tip: link 2's contact within tip_tol of its end (joint 2 sits l = 1 along link 1)
        flags[2, j] = flags[1, j] and ((vec[1, j, 0] - np.cos(a1)) * np.cos(a2)
                                       + (vec[1, j, 1] - np.sin(a1)) * np.sin(a2) > 1.0 - tip_tol)
