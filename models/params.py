"""Frozen, validated parameter groups shared by the analytic solver and the engine.

Angles are stored in degrees (as the paper and the CLI give them), lengths in
link lengths. Each group validates itself at construction and raises
:class:`ParameterError` naming the field, its value and the valid range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .bounds import BOUNDS
from .errors import ParameterError
from .options import JamRule, Link1Policy


def _finite(owner: str, name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{owner}.{name}={value!r} must be a real number")
    if not math.isfinite(value):
        raise ParameterError(f"{owner}.{name}={value!r} must be finite")
    return float(value)


def _check(owner: str, name: str, value, ok: bool, valid: str) -> None:
    if not ok:
        raise ParameterError(f"{owner}.{name}={value!r} is out of range; valid: {valid}")


def _reals(owner: str, name: str, value, length: int | None, valid: str) -> tuple[float, ...]:
    """A tuple or list of finite real numbers (of the given length, if any), as floats."""
    ok = isinstance(value, (tuple, list)) and (length is None or len(value) == length)
    _check(owner, name, value, ok, valid)
    return tuple(_finite(owner, name, v) for v in value)


class _Params:
    """Shared helpers: a plain dict of the fields, and a stable key for caches and stores."""

    def as_dict(self) -> dict:
        # the fields are scalars, enums and tuples of scalars: a shallow copy is asdict's result
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def replace(self, **changes):
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return type(self)(**values)


@dataclass(frozen=True)
class FingerDesign(_Params):
    """One finger design; the left finger is the mirror image of the right one.

    Attributes:
        phi1_deg: rest angle of link 1 from +x [deg], phi1 >= 0.
        phi2_deg: rest angle of link 2 relative to link 1 [deg], phi2 >= 0, phi1 + phi2 <= 90.
        k_ratio: joint stiffness ratio k1/k2 [-], in ``bounds.BOUNDS['k_ratio']`` (1e-3..1e3).
        k2: stiffness of joint 2 [torque per rad]; scales forces only.
        link_length: length l of each link [length unit]; everything else is normalised by it.
    """

    phi1_deg: float
    phi2_deg: float
    k_ratio: float = 1.0
    k2: float = 1.0
    link_length: float = 1.0

    def __post_init__(self):
        o = "FingerDesign"
        p1 = _finite(o, "phi1_deg", self.phi1_deg)
        p2 = _finite(o, "phi2_deg", self.phi2_deg)
        _check(o, "phi1_deg", p1, p1 >= 0.0, "phi1_deg >= 0 and phi1_deg + phi2_deg <= 90")
        _check(o, "phi2_deg", p2, p2 >= 0.0, "phi2_deg >= 0 and phi1_deg + phi2_deg <= 90")
        _check(o, "phi1_deg + phi2_deg", p1 + p2, p1 + p2 <= 90.0 + 1e-12, "phi1_deg + phi2_deg <= 90")
        BOUNDS["k_ratio"].check(o, "k_ratio", _finite(o, "k_ratio", self.k_ratio))
        k2 = _finite(o, "k2", self.k2)
        _check(o, "k2", k2, k2 > 0.0, "k2 > 0")
        ll = _finite(o, "link_length", self.link_length)
        _check(o, "link_length", ll, ll > 0.0, "link_length > 0")

    @property
    def phi1(self) -> float:
        """Rest angle of link 1 [rad]."""
        return math.radians(self.phi1_deg)

    @property
    def phi2(self) -> float:
        """Rest angle of link 2 relative to link 1 [rad]."""
        return math.radians(self.phi2_deg)

    @property
    def k1(self) -> float:
        """Stiffness of joint 1 [torque per rad]."""
        return self.k_ratio * self.k2

    @property
    def degenerate(self) -> str | None:
        """'phi1=0' (starts at the deflection limit) or 'phi2=0' (straight finger), else None (problem.md section 2.5)."""
        if self.phi1_deg == 0.0:
            return "phi1=0"
        if self.phi2_deg == 0.0:
            return "phi2=0"
        return None


@dataclass(frozen=True)
class GraspObject(_Params):
    """The fixed circular object, in link lengths.

    Attributes:
        r: radius [l], in ``bounds.BOUNDS['r']`` (0.001..4).
        xc: distance of the centre from the grasper centreline [l]; the right
            finger sees xc, the left finger sees -xc; in ``bounds.BOUNDS['xc']`` (-10..10).
    """

    r: float
    xc: float = 0.0

    def __post_init__(self):
        o = "GraspObject"
        BOUNDS["r"].check(o, "r", _finite(o, "r", self.r))
        BOUNDS["xc"].check(o, "xc", _finite(o, "xc", self.xc))


@dataclass(frozen=True)
class Scenario(_Params):
    """The push: friction, speed, how far it may go, and the link-1 policy.

    Attributes:
        mu: Coulomb friction coefficient, static = kinetic [-], 0..10 (paper: 2).
        push_speed: engine base speed [l/s], 0.001..10.
        travel_limit: the largest travel after first contact considered [l], > 0;
            the object reaches the face long before the default.
        link1_policy: 'push' or 'actuate' (problem.md section 2, item 3).
        jam_rule: 'snap' or 'stop': what happens where equilibrium is lost (problem.md section 2, item 4).
    """

    mu: float = 2.0
    push_speed: float = 0.1
    travel_limit: float = 4.0
    link1_policy: Link1Policy = Link1Policy.PUSH
    jam_rule: JamRule = JamRule.SNAP

    def __post_init__(self):
        o = "Scenario"
        BOUNDS["mu"].check(o, "mu", _finite(o, "mu", self.mu))
        BOUNDS["push_speed"].check(o, "push_speed", _finite(o, "push_speed", self.push_speed))
        t = _finite(o, "travel_limit", self.travel_limit)
        _check(o, "travel_limit", t, t > 0.0, "travel_limit > 0")
        object.__setattr__(self, "link1_policy", Link1Policy.parse(self.link1_policy))
        object.__setattr__(self, "jam_rule", JamRule.parse(self.jam_rule))

    def as_dict(self) -> dict:
        d = super().as_dict()
        d["link1_policy"] = self.link1_policy.value
        d["jam_rule"] = self.jam_rule.value
        return d


INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")
_RK4_REAL_LIMIT = 2.785  # classical RK4 is stable for h / tau < 2.785 on a first-order lag (its region's real-axis end)
CONES = ("elliptic", "pyramidal")
SOLVERS = ("newton", "cg", "pgs")


@dataclass(frozen=True)
class EngineOptions(_Params):
    """MuJoCo settings of the engine model (problem.md section 7).

    Attributes:
        timestep: simulation time step [s], 1e-6..0.1.
        integrator: one of INTEGRATORS.
        cone: friction cone, 'elliptic' or 'pyramidal'.
        impratio: frictional-to-normal impedance ratio [-], >= 1.
        noslip_iterations: noslip solver iterations [-], >= 0.
        solver: constraint solver, one of SOLVERS.
        iterations: constraint solver iterations, >= 1.
        tolerance: constraint solver tolerance [-], >= 0.
        solref: contact (time constant [s], damping ratio [-]), both > 0.
        solimp: contact impedance (dmin, dmax, width, midpoint, power).
        eps: capsule radius of the links [l], > 0; the object cylinder has radius r - eps.
        joint_damping: damping of each finger joint per unit of its stiffness [s], >= 0:
            both joints relax towards equilibrium with this time constant.
        start_gap: distance [l] between the object and the rest finger when the push starts, > 0.
        joint_inertia: rotor inertia (armature) of each finger joint per unit of its
            stiffness [s^2], > 0: both joints oscillate at 1/sqrt(joint_inertia) rad/s,
            critically damped when joint_damping = 2 sqrt(joint_inertia).
        link_mass: mass of each link, a uniform rod [per unit k2 s^2/l^2], > 0; kept
            negligible against joint_inertia so that each joint has its own time scale.
        drive_response: time constant of the base's speed tracking, base mass / drive gain [s],
            > 0: the base's mass follows the drive's gain, so the servo's response (and its
            stability at the time step) is the same at every push speed.
        jam_slowdown: fraction of the push speed the base loses when its drive reaches
            jam_force, 0 < jam_slowdown < 1: the drive is a velocity servo of gain
            jam_force / (jam_slowdown x push_speed), so that a blocked base always
            saturates it, at any push speed (a fixed gain could not reach the bound
            at slow speeds, and no push could ever jam).
        jam_force: the base drive's force bound [k2/l], > 0: the push is jammed
            when the drive needs this much force to keep the prescribed speed.
        penetration_tol: deepest finger-object penetration accepted [l], > 0;
            beyond it the trial is an engine error.
        limit_tol: joint 1's soft range counts as reached when a1 <= limit_tol [rad], >= 0.
        max_joint_speed: a finger joint turning faster than this [rad/s], > 0, is an
            engine error (an instability, not a quasi-static push: a released finger
            springs back at about 1 / sqrt(joint_inertia) rad/s per rad).
        check_every: substeps between two classifications (one control step), >= 1.
        touch_margin: a finger contact counts as touching while the link is within
            this distance of the object [l], >= 0. MuJoCo's convex friction model
            lifts a sliding contact off by about mu times its slip (sub-1e-3 l
            bounces, see the README's "Engine settings"); the finger pairs get
            margin 0 and gap = touch_margin, so a contact inside the band is
            detected but carries no force: the physics is that of a plain contact.

    The time step must resolve every time constant of the model (checked together, :meth:`check_time_step`;
    MuJoCo's explicit stability limit is h < 2 / omega for a term it integrates explicitly):

    - ``solref[0] >= 2 x timestep``: the contacts' and joint 1's limit time constant. Below it MuJoCo's
      ``refsafe`` silently uses 2 x timestep instead, so the model would not be the one asked for.
    - ``timestep < 2 sqrt(joint_inertia)`` (``2 sqrt(2)`` under rk4): the joints oscillate at
      1 / sqrt(joint_inertia) rad/s and every integrator here treats the springs explicitly.
    - under euler and rk4, ``timestep < 2 x drive_response`` (rk4: 2.785 x): only implicitfast and
      implicit integrate the base drive's velocity gain implicitly; explicitly, a first-order lag of time
      constant tau is stable for h < 2 tau (rk4's region reaches 2.785 tau on the real axis).
    - under rk4, ``timestep < 2.785 x joint_inertia / joint_damping``: the joints' fastest damped
      time constant; euler, implicitfast and implicit integrate joint damping implicitly.
    """

    timestep: float = 0.0025
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 3
    solver: str = "newton"
    iterations: int = 100
    tolerance: float = 1e-10
    solref: tuple[float, float] = (0.01, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.9999, 0.001, 0.5, 2.0)
    eps: float = 0.01
    joint_damping: float = 0.1
    start_gap: float = 0.02
    joint_inertia: float = 0.0025
    link_mass: float = 1e-6
    drive_response: float = 0.001
    jam_slowdown: float = 0.5
    jam_force: float = 100.0
    penetration_tol: float = 0.01
    limit_tol: float = 1e-3
    max_joint_speed: float = 100.0
    check_every: int = 1
    touch_margin: float = 0.002

    def __post_init__(self):
        o = "EngineOptions"
        dt = _finite(o, "timestep", self.timestep)
        BOUNDS["timestep"].check(o, "timestep", dt)
        _check(o, "integrator", self.integrator, self.integrator in INTEGRATORS, ", ".join(INTEGRATORS))
        _check(o, "cone", self.cone, self.cone in CONES, ", ".join(CONES))
        _check(o, "solver", self.solver, self.solver in SOLVERS, ", ".join(SOLVERS))
        ir = _finite(o, "impratio", self.impratio)
        _check(o, "impratio", ir, ir >= 1.0, "impratio >= 1")
        for name, low in (("noslip_iterations", 0), ("iterations", 1), ("check_every", 1)):
            v = getattr(self, name)
            _check(o, name, v, isinstance(v, int) and not isinstance(v, bool) and v >= low, f"integer >= {low}")
        tol = _finite(o, "tolerance", self.tolerance)
        _check(o, "tolerance", tol, tol >= 0.0, "tolerance >= 0")
        sr_valid = "(timeconst > 0, dampratio > 0)"
        sr = _reals(o, "solref", self.solref, 2, sr_valid)
        _check(o, "solref", self.solref, sr[0] > 0 and sr[1] > 0, sr_valid)
        si_valid = "(0 < dmin <= dmax < 1, width > 0, 0 < midpoint < 1, power >= 1)"
        si = _reals(o, "solimp", self.solimp, 5, si_valid)
        _check(o, "solimp", self.solimp, 0 < si[0] <= si[1] < 1 and si[2] > 0 and 0 < si[3] < 1 and si[4] >= 1,
               si_valid)
        object.__setattr__(self, "solref", sr)
        object.__setattr__(self, "solimp", si)
        eps = _finite(o, "eps", self.eps)
        _check(o, "eps", eps, 0.0 < eps <= 0.1, "0 < eps <= 0.1")
        jd = _finite(o, "joint_damping", self.joint_damping)
        _check(o, "joint_damping", jd, jd >= 0.0, "joint_damping >= 0")
        g = _finite(o, "start_gap", self.start_gap)
        _check(o, "start_gap", g, g > 0.0, "start_gap > 0")
        js = _finite(o, "jam_slowdown", self.jam_slowdown)
        _check(o, "jam_slowdown", js, 0.0 < js < 1.0, "0 < jam_slowdown < 1")
        for name in ("joint_inertia", "link_mass", "drive_response", "jam_force", "penetration_tol",
                     "max_joint_speed"):
            v = _finite(o, name, getattr(self, name))
            _check(o, name, v, v > 0.0, f"{name} > 0")
        tm = _finite(o, "touch_margin", self.touch_margin)
        _check(o, "touch_margin", tm, 0.0 <= tm <= 0.01, "0 <= touch_margin <= 0.01 l")
        lt = _finite(o, "limit_tol", self.limit_tol)
        _check(o, "limit_tol", lt, lt >= 0.0, "limit_tol >= 0")
        self.check_time_step()

    def check_time_step(self) -> None:
        """Raise ParameterError naming every time constant the time step cannot resolve (see the class docstring)."""
        dt, rk4 = self.timestep, self.integrator == "rk4"
        lag = {"euler": 2.0, "rk4": _RK4_REAL_LIMIT}.get(self.integrator)  # None: the drive's gain is implicit
        # (time constant's name, its value [s], largest timestep / value, whether equality is allowed, what it is)
        bounds = [("solref[0]", self.solref[0], 0.5, True,
                   "contact and joint-limit time constant; MuJoCo's refsafe would silently use 2 x timestep"),
                  ("sqrt(joint_inertia)", math.sqrt(self.joint_inertia), 2 * math.sqrt(2) if rk4 else 2.0, False,
                   "the joints' oscillation time scale; the springs are explicit")]
        if lag is not None:
            bounds.append(("drive_response", self.drive_response, lag, False,
                           f"the base drive's time constant; its velocity gain is explicit under {self.integrator}"))
        if rk4 and self.joint_damping > 0:
            bounds.append(("joint_inertia / joint_damping", self.joint_inertia / self.joint_damping, _RK4_REAL_LIMIT,
                           False, "the joints' damping time constant; damping is explicit under rk4"))
        bad = [f"{name}={tau:.4g} s ({what}): valid: timestep {'<=' if equal else '<'} {factor:.4g} x {name} "
               f"= {factor * tau:.4g} s" for name, tau, factor, equal, what in bounds
               if not (dt <= factor * tau if equal else dt < factor * tau)]
        if bad:
            raise ParameterError(f"EngineOptions.timestep={dt!r} s with integrator={self.integrator} cannot resolve "
                                 + "; ".join(bad))

    def check_object(self, obj: GraspObject) -> None:
        """The object cylinder has radius r - eps, so r must exceed eps."""
        if not obj.r > self.eps:
            raise ParameterError(
                f"GraspObject.r={obj.r!r} is out of range for the engine; valid: r > EngineOptions.eps={self.eps!r}"
            )
