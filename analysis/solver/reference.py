"""A plain, slow reference push: the full equations of :mod:`.statics`, solved by scipy, fixed steps.

It follows the same contact-state rules as the compiled kernel (problem.md section 2)
but shares none of its reductions: every state is the full residual system in
(th1, th2) plus its contact parameter and force, solved by
``scipy.optimize.fsolve`` from the previous step, on a uniform travel grid,
with each event located by bisection. Tests run both on a sample and require
the same ending and the same final deflections; it is far too slow for a sweep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from compliant_grasp.models import ContactState, FingerDesign, JamRule, Link1Policy, Scenario

from . import kernel
from .statics import contact_frame, joints, torque_residual

CS = ContactState


@dataclass(frozen=True)
class ReferencePush:
    """How a reference push ended: ending name, travel [l], final th1, th2 [rad], states visited."""

    ending: str
    travel: float
    theta1: float
    theta2: float
    states: tuple


def _unit(a):
    return np.array([math.cos(a), math.sin(a)])


class _Finger:
    """One push's state: design, object, friction, and the references of the current contact state."""

    def __init__(self, design: FingerDesign, r: float, xc: float, yc0: float, mu: float):
        self.d, self.r, self.xc, self.yc0, self.mu = design, r, xc, yc0, mu
        self.d0 = np.zeros(2)
        self.s0 = self.a0 = 0.0
        self.sigma = 1.0

    def centre(self, y):
        return np.array([self.xc, self.yc0 - y])

    def residual(self, state, x, y):
        """The state's full residual at unknowns x (th1, th2, then s and/or f_n)."""
        d, r, c = self.d, self.r, self.centre(y)
        th1, th2 = x[0], x[1]
        j, tip, a1, a2 = joints(d, th1, th2)
        if state is CS.TIP_STICK:
            return tip - (c + self.d0)
        if state is CS.TIP_SLIDE:
            n, t = contact_frame(tip, c, r)
            force = x[2] * (n + self.sigma * self.mu * t)
            return np.concatenate([[np.dot(tip - c, tip - c) - r * r], torque_residual(d, th1, th2, tip, force, 2)])
        base, angle, link = (j, a2, 2) if state in (CS.LINK2_ROLL, CS.LINK2_SLIDE) else (np.zeros(2), a1, 1)
        u = _unit(angle)
        point = base + x[2] * u
        tangency = c - point - r * np.array([-u[1], u[0]])
        if state is CS.LINK2_ROLL:
            return np.concatenate([tangency, [x[2] - self.s0 - r * (a2 - self.a0)]])
        if state is CS.LINK2_SLIDE:
            n, t = contact_frame(point, c, r)
            force = x[3] * (n + self.sigma * self.mu * t)
            return np.concatenate([tangency, torque_residual(d, th1, th2, point, force, 2)])
        return np.concatenate([tangency, [th2]])  # link 1: nothing loads joint 2

    def forces(self, state, x, y):
        """(contact point, f_n, f_t) of a solved state; sticking forces from the torque balance."""
        d, c = self.d, self.centre(y)
        j, tip, a1, a2 = joints(d, x[0], x[1])
        if state in (CS.TIP_STICK, CS.TIP_SLIDE):
            point = tip
        else:
            base, angle = (j, a2) if state in (CS.LINK2_ROLL, CS.LINK2_SLIDE) else (np.zeros(2), a1)
            point = base + x[2] * _unit(angle)
        n, t = contact_frame(point, c, self.r)
        if state in (CS.TIP_SLIDE, CS.LINK2_SLIDE):
            fn = x[-1]
            return point, fn, self.sigma * self.mu * fn
        if state is CS.LINK1_SLIDE:
            fn = -d.k_ratio * x[0] / x[2]
            return point, fn, 0.0
        # sticking: solve the two torque equations for (f_n, f_t)
        cols = [torque_residual(d, x[0], x[1], point, v, 2) - torque_residual(d, x[0], x[1], point, 0 * v, 2)
                for v in (n, t)]
        a = -np.array(cols).T
        rhs = np.array([d.k_ratio * x[0], x[1]])
        fn, ft = np.linalg.lstsq(a, rhs, rcond=None)[0]
        return point, fn, ft

    def slip(self, state, x, y):
        """The slip coordinate: r b for the tip, r a - s along a link."""
        c = self.centre(y)
        j, tip, a1, a2 = joints(self.d, x[0], x[1])
        if state in (CS.TIP_STICK, CS.TIP_SLIDE):
            return self.r * math.atan2(tip[0] - c[0], -(tip[1] - c[1]))
        return self.r * (a2 if state in (CS.LINK2_ROLL, CS.LINK2_SLIDE) else a1) - x[2]


def _solve(f, state, x0, y):
    x, info, ok, _ = fsolve(lambda x: f.residual(state, x, y), x0, full_output=True, xtol=1e-13)
    return x if ok == 1 and np.max(np.abs(f.residual(state, x, y))) < 1e-10 else None


def _reach(f, state, x, y0, y1):
    """Continue a solution from y0 to y1 in substeps (a far start can fail); None when none continues."""
    for m in (1, 4, 16):
        xs = x
        for i in range(1, m + 1):
            xs = _solve(f, state, xs, y0 + (y1 - y0) * i / m)
            if xs is None:
                break
        if xs is not None:
            return xs
    return None


def _violation(f, state, x, y, x_next):
    """The first violated condition of the state at x (same order as the kernel), or None."""
    d, r, mu = f.d, f.r, f.mu
    j, tip, a1, a2 = joints(d, x[0], x[1])
    c = f.centre(y)
    if a1 < -1e-12 or a1 > math.pi + 1e-12:
        return "deflection_limit"
    other = (j, j + _unit(a2)) if state is CS.LINK1_SLIDE else (np.zeros(2), j)
    e = other[1] - other[0]
    q = other[0] + min(1.0, max(0.0, np.dot(c - other[0], e) / np.dot(e, e))) * e
    if np.linalg.norm(c - q) < r - 1e-12:
        return "two_point"
    point, fn, ft = f.forces(state, x, y)
    if state in (CS.TIP_SLIDE, CS.LINK2_SLIDE, CS.LINK1_SLIDE) and fn < -1e-12:
        return "released"
    if state in (CS.TIP_STICK, CS.TIP_SLIDE):
        b = math.atan2(tip[0] - c[0], -(tip[1] - c[1]))
        if b < -math.pi / 2 - 1e-12 or b < a2 - math.pi - 1e-12:
            return "released"
        if b > a2 + 1e-12:
            return "to_link2"
    elif state in (CS.LINK2_ROLL, CS.LINK2_SLIDE) and x[2] > 1 + 1e-12:
        return "to_tip"
    if state in (CS.TIP_STICK, CS.LINK2_ROLL) and mu * fn - abs(ft) < -1e-12 * (1 + abs(fn)) and y > f.grace:
        return "cone"
    if state in (CS.TIP_SLIDE, CS.LINK2_SLIDE) and x_next is not None:
        if f.sigma * (f.slip(state, x_next, y + 1e-7) - f.slip(state, x, y)) > 1e-9 * 1e-7:
            return "slip"
    return None


def reference_push(design: FingerDesign, r: float, xc: float, scenario: Scenario, dy: float = 1e-3) -> ReferencePush:
    """The right finger's push by the reference method; first contact from the kernel's geometry."""
    site, yc0, param = kernel.first_contact(kernel.params(design.phi1, design.phi2, design.k_ratio, r, xc, scenario.mu))
    if site == kernel.SITE_NONE or yc0 < r - 1e-12:
        return ReferencePush("no_contact", 0.0, 0.0, 0.0, ())
    if scenario.link1_policy is Link1Policy.ACTUATE and site == kernel.SITE_LINK1:
        raise NotImplementedError("the reference covers the push policy only")
    if scenario.jam_rule is not JamRule.STOP:
        raise NotImplementedError("the reference covers jam_rule 'stop' only (a loss of equilibrium ends it jammed)")
    f = _Finger(design, r, xc, yc0, scenario.mu)
    f.grace = -1.0
    if site == kernel.SITE_TIP:
        state, x = CS.TIP_STICK, np.zeros(2)
        f.d0 = joints(design, 0, 0)[1] - f.centre(0)
    elif site == kernel.SITE_LINK2:
        state, x = CS.LINK2_ROLL, np.array([0.0, 0.0, param])
        f.s0, f.a0 = param, design.phi1 + design.phi2
    else:
        state, x = CS.LINK1_SLIDE, np.array([0.0, 0.0, param])
    y, y_face, visited, switches = 0.0, yc0 - r, [state], []
    while True:
        y_new = min(y + dy, y_face)
        h = y_new - y
        x_new = None
        while x_new is None and h > 1e-9:
            x_new = _solve(f, state, x, y + h)
            if x_new is not None and max(abs(x_new[0] - x[0]), abs(x_new[1] - x[1])) > math.radians(1):
                x_new = None
            if x_new is None:
                h /= 2
        if x_new is None:
            return ReferencePush("jammed", y, x[0], x[1], tuple(visited))
        y_new = y + h
        ev = _violation(f, state, x_new, y_new, _solve(f, state, x_new, y_new + 1e-7))
        if ev is None:
            x, y = x_new, y_new
            if y >= y_face:
                return ReferencePush("deflection_limit", y, x[0], x[1], tuple(visited))
            continue
        lo, hi, x_lo = y, y_new, x
        while hi - lo > 1e-11:
            ym = 0.5 * (lo + hi)
            xm = _reach(f, state, x_lo, lo, ym)
            e = None if xm is None else _violation(f, state, xm, ym, _solve(f, state, xm, ym + 1e-7))
            if xm is not None and e is None:
                lo, x_lo = ym, xm
            else:
                hi = ym  # a real event, once found, outranks a later solver failure
                ev = e or ev
        x, y = x_lo, lo
        if ev == "no solution":
            return ReferencePush("jammed", y, x[0], x[1], tuple(visited))
        if ev in ("deflection_limit", "two_point", "released"):
            return ReferencePush(ev, y, x[0], x[1], tuple(visited))
        switches = [s for s in switches if y - s < kernel.CHATTER_TRAVEL] + [y]
        if len(switches) > kernel.CHATTER:
            return ReferencePush("jammed", y, x[0], x[1], tuple(visited))
        point, fn, ft = f.forces(state, x, y)
        c = f.centre(y)
        j, tip, a1, a2 = joints(design, x[0], x[1])
        if ev == "cone":
            xh = _solve(f, state, x, hi)
            f.sigma = 1.0 if f.forces(state, xh if xh is not None else x, hi)[2] >= 0 else -1.0
            state = CS.TIP_SLIDE if state is CS.TIP_STICK else CS.LINK2_SLIDE
            x = np.append(x, fn)
        elif ev == "slip":
            state = CS.TIP_STICK if state is CS.TIP_SLIDE else CS.LINK2_ROLL
            x = x[:2] if state is CS.TIP_STICK else x[:3]
            f.d0 = tip - c
            f.s0, f.a0 = (x[2], a2) if state is CS.LINK2_ROLL else (0.0, 0.0)
            probe = _solve(f, state, x, y + kernel.REVERSAL_PROBE)
            if probe is None or f.mu * f.forces(state, probe, y + kernel.REVERSAL_PROBE)[1] < \
                    abs(f.forces(state, probe, y + kernel.REVERSAL_PROBE)[2]):
                return ReferencePush("jammed", y, x[0], x[1], tuple(visited))
            f.grace = y + kernel.REVERSAL_PROBE
        elif ev == "to_link2":
            s = float(np.dot(tip - j, _unit(a2)))
            sliding = state is CS.TIP_SLIDE
            state = CS.LINK2_SLIDE if sliding else CS.LINK2_ROLL
            f.s0, f.a0 = s, a2
            x = np.array([x[0], x[1], s, fn]) if sliding else np.array([x[0], x[1], s])
        elif ev == "to_tip":
            sliding = state is CS.LINK2_SLIDE
            state = CS.TIP_SLIDE if sliding else CS.TIP_STICK
            f.d0 = tip - c
            x = np.array([x[0], x[1], fn]) if sliding else x[:2]
        visited.append(state)
