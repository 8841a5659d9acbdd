"""A deterministic stand-in backend for the store, sweep, comparison and report tests (never shipped).

The right finger at xc: two-point contact for xc below ``edge`` (its larger
contact angle grows as xc shrinks, so stricter readings succeed further in),
otherwise released while xc is within reach, else no contact. The left finger
(the right one at -xc) touches only when xc < r, then ends at the deflection
limit. ``shift`` moves the edge, to make a second backend that disagrees;
``speed_shift`` moves it with the push speed (by speed_shift per 0.3 l/s above
0.1 l/s, outwards where phi2 is a multiple of 10 deg, inwards elsewhere), to
stand for a speed-dependent engine.

Designs with phi1 >= 45 deg lose equilibrium on the right finger's two-point
branch at travel ``SNAP_TRAVEL`` (+ ``snap_dt``): under ``jam_rule=snap`` the
finger snaps there (one SnapEvent landing in tip_slide) and goes on as before;
under ``stop`` that push ends ``jammed`` there.
"""

from __future__ import annotations

import math
import time

import numpy as np

from compliant_grasp.models import (
    ContactPoint, ContactSite, ContactState, Ending, Finger, FingerPath, FingerResult, JamRule, SnapEvent,
    TrialResult, rest_reach,
)
from compliant_grasp.analysis.runs import Runner


def _path(n, states, th1_end, th2_end):
    y = np.linspace(0.0, 0.3, n)
    return FingerPath(y, np.linspace(0, th1_end, n), np.linspace(0, th2_end, n), tuple(states),
                      np.full(n, 0.5), np.full(n, 0.5), np.linspace(0, 1, n), np.linspace(0, 0.5, n))


SNAP_TRAVEL = 0.1  # travel of the fake's snap [l]
JAM_MESSAGE = "jammed: no quasi-static state continues the path"


def fake_trial(design, obj, scenario, backend="fake", shift=0.0, snap_dt=0.0, speed_shift=0.0) -> TrialResult:
    edge = 0.2 + 0.002 * design.phi2_deg + shift + (0.02 if design.k_ratio < 1 else 0.0)
    edge += speed_shift * (scenario.push_speed - 0.1) / 0.3 * (1 if design.phi2_deg % 10 == 0 else -1)
    reach = rest_reach(design) + obj.r
    link1 = obj.xc < 0.1
    actuated = link1 and scenario.link1_policy.value == "actuate"
    if obj.xc < edge:
        beta_max = math.radians(60 + 200 * (edge - obj.xc) + (10 if actuated else 0))
        contacts = (ContactPoint(ContactSite.LINK1, 0.3, 0.2, math.radians(30)),
                    ContactPoint(ContactSite.TIP, 0.6, 0.8, beta_max))
        states = [ContactState.TIP_STICK] * 30 + [ContactState.TIP_SLIDE] * 40 + [ContactState.TWO_POINT]
        site = ContactSite.LINK1 if link1 else ContactSite.TIP
        right = FingerResult(Finger.RIGHT, Ending.TWO_POINT, site, 1.5, 0.3, -0.2, -0.4, contacts,
                             _path(len(states), states, -0.2, -0.4))
        if design.phi1_deg >= 45:
            y = SNAP_TRAVEL + snap_dt
            if scenario.jam_rule is JamRule.SNAP:
                snap = SnapEvent(y, -0.05, -0.1, -0.08, -0.2, ContactState.TIP_SLIDE)
                right = FingerResult(Finger.RIGHT, Ending.TWO_POINT, site, 1.5, 0.3, -0.2, -0.4, contacts,
                                     _path(len(states), states, -0.2, -0.4), snaps=(snap,))
            else:
                right = FingerResult(Finger.RIGHT, Ending.JAMMED, site, 1.5, y, -0.05, -0.1, (),
                                     _path(30, states[:30], -0.05, -0.1), message=JAM_MESSAGE)
    elif obj.xc <= reach:
        states = [ContactState.TIP_SLIDE] * 20
        right = FingerResult(Finger.RIGHT, Ending.RELEASED, ContactSite.TIP, 1.4, 0.2, -0.1, -0.1, (),
                             _path(20, states, -0.1, -0.1))
    else:
        right = FingerResult(Finger.RIGHT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())
    if obj.xc < obj.r:
        states = [ContactState.LINK2_SLIDE] * 10
        left = FingerResult(Finger.LEFT, Ending.DEFLECTION_LIMIT, ContactSite.LINK2, 1.2, 0.5, -0.3, 0.0, (),
                            _path(10, states, -0.3, 0.0))
    else:
        left = FingerResult(Finger.LEFT, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())
    return TrialResult(backend, design, obj, scenario, right, left)


def fake_runner(name="fake", options=None, chunk=None, delay=0.0, shift=0.0, stop=None, snap_dt=0.0,
                speed_shift=0.0) -> Runner:
    def run(specs):
        for d, o, s in specs:
            if delay:
                time.sleep(delay)
            yield [fake_trial(d, o, s, name, shift, snap_dt, speed_shift)]

    return Runner(name, options, run, chunk) if stop is None else Runner(name, options, run, chunk, stop)
