"""The grasp test's options and records (problem.md section 8): close, rigid hold, compliant hold.

The contract, shared by the engine (``compliant_grasp.sim.grasp_trials``), the
closure theory (``models.grasp_theory``) and the grasp study:

- Frame: the grasper frame at the end of the push under test, base joints at
  the origin, approach along +y, the right finger on the +x side. Lengths [l],
  forces [grip_torque / l] unless a field says otherwise, angles [rad] inside
  the records (``*_deg`` properties and ``to_json`` give degrees).
- A grasp test starts from one finger's push (the *finger under test*) that
  touched the object and ended ``two_point``, ``deflection_limit`` or
  ``jammed``: the robot stops at the travel where that push ended, with the
  other finger in the state its own push reached at the same robot travel.
- :class:`ClosedGrasp` is the state after the close: both fingers' joint
  angles, every contact on the object (both fingers' links and the robot
  face), each with its point on the line model, its inward unit normal (the
  direction of the normal force ON the object: from the contact towards the
  object's centre) and its normal force.
- :class:`HoldResult` holds the rigid hold's per-direction centre displacement
  with mu = 0 (form) and with the scenario's mu (force), the verdict, and the
  compliant hold's per-direction strength. Direction k is the disturbance force
  ``(cos t_k, sin t_k)`` with ``t_k = 2 pi k / directions`` (from +x,
  counter-clockwise), applied at the object's centre (no moment).
- A :class:`GraspResult` with ``status`` ERROR carries ``closed = hold = None``
  and the reason in ``message``: an engine failure is never a verdict.

Records are frozen; new fields are added with defaults, none is renamed.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields

import numpy as np

from .errors import ParameterError
from .outcomes import Finger, Status
from .results import ContactPoint, Ending

# the push endings after which a grasp is tested: the object touched a finger and stayed there
GRASPED_ENDINGS = (Ending.TWO_POINT, Ending.DEFLECTION_LIMIT, Ending.JAMMED)


def _positive(name: str, value, low: float, high: float, low_open: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"GraspOptions.{name}={value!r} must be a finite real number")
    ok = (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ParameterError(f"GraspOptions.{name}={value!r} is out of range; valid: {bracket}{low:g}, {high:g}]")
    return float(value)


@dataclass(frozen=True)
class GraspOptions:
    """The parameters of the close and both holds (problem.md section 8), each with its reason.

    Attributes:
        grip_torque: the torque each finger joint's actuator applies at the end of
            the close [k2 rad, i.e. k2 x 1 rad], in (0, 10]. One tendon over equal
            pulleys: both joints of a finger get the same torque. Default 1: the
            torque of a spring deflected by one radian, the scale of the push's own
            spring torques.
        close_speed: the rate at which a finger joint driven by grip_torque turns
            while nothing stops it [rad/s], in (0, 10]: the close's joints carry a
            damping grip_torque / close_speed. Default 0.5: a free tip meets the
            object at about 1 l/s and dents it by about penetration_tol for a few
            contact time constants (only the settled state must stay within it).
        close_response: the time constant of a close joint's speed [s], in (0, 1]:
            its rotor inertia is close_response x grip_torque / close_speed. Default
            0.05, twenty time steps: with the push model's inertia (a time constant
            of about 1e-4 s, far below the 2.5e-3 s step) a sliding contact in the
            close chatters and a third of the closes never came to rest. The closed
            state is an equilibrium, which inertia does not move.
        hold_mu: the friction coefficient of the rigid hold with friction, in [0, 10],
            or None (default) for the scenario's mu. The push and the close always
            use the scenario's mu; this lets the critical-friction test hold the
            same closed grasp at 0.8 and 1.25 times its critical mu.
        close_time: how long grip_torque is applied before the close is first judged
            at rest [s], in (0, 60]; a close still moving then runs on, settle_time at a
            time, up to a further close_time. Default 5: a joint that meets nothing
            turns 2.5 rad, past joint 1's whole range (90 deg).
        settle_time: time added to the close before the closed state is read [s],
            in (0, 60]. Default 1.
        directions: number of disturbance directions, evenly spaced from +x,
            integer in [12, 360]. Default 16 (the issue asks for at least 12; 16
            puts a direction on both axes and both diagonals).
        residual_grip: share of the grip's preload kept in the frictionless (form)
            rigid hold, in [0, 1]. The fingers are welded at their closed angles,
            where the grip is stored in the soft contacts' penetration; each
            contact's rest distance (its pair margin) is set to (1 - share) x its
            penetration at the close, so it pushes with share x its closed force.
            Default 0: no preload and no gap (backing the fingers off instead opens
            a gap at one contact of a finger that touches twice). Without friction
            a preload resists nothing the normals cannot, so the form verdict does
            not depend on it (tested against 1).
        force_preload: the preload of the rigid hold with the scenario's mu, as a
            multiple of the grip stored at the close, in [0, 1000] (above 1 the
            contacts' rest distance lies deeper than their closed penetration).
            Default 100. Force closure is the friction cones' ability to resist
            any force once the fingers squeeze hard enough; welded fingers squeeze
            only with a stored force, and the squeeze a force needs grows without
            bound as mu falls to the grasp's critical friction mu*. At 100 the
            closed grasps of the sample (problem.md section 8.6) hold at 1.25 mu*
            and let go at 0.8 mu*, as theory says (at 10 they held only from about
            4 mu*; at 1 the verdict depends on test_force; at 0 friction holds
            what the normals hold). The stored forces act through penetrations
            near 1e-3 l, below hold_distance.
        test_force: the rigid hold's disturbance magnitude [grip_torque / l], in
            (0, 100]. Default 1: the order of the grip's own contact forces.
        hold_distance: the rigid hold holds in a direction when the centre moves
            less than this [l] during the ramp and the hold, in (0, 0.5]. Default
            0.01: ten times the contact compliance's displacement at test_force,
            a hundredth of the escape of an unheld object in the same time.
        rigid_ramp_time: time over which the rigid hold's force ramps to
            test_force [s], in (0, 60]. Default 0.5.
        rigid_hold_time: time test_force is then held [s], in (0, 60]. Default 0.5.
        max_force: the compliant hold's ramp ends here [grip_torque / l], in
            (0, 100]; a direction held to the end has strength ``inf``. Default 8:
            well above the 2 to 3 at which wrapped grasps have been seen to let go.
        force_rate: the compliant hold's ramp rate [grip_torque / l per s], in
            (0, 100]. Default 1: the fingers relax in 0.1 s, so the force at
            release overshoots the quasi-static strength by about 0.1 grip_torque / l.
        escape_distance: in the compliant hold the object has left when no finger
            touches it (within EngineOptions.touch_margin) and its centre has moved
            more than release_distance, or its centre has moved more than
            escape_distance [l], in (0, 10]. Default 2: beyond a finger's reach.
        release_distance: see escape_distance [l], in (0, 1]. Default 0.05: a
            sliding contact lifts off for a step or two without letting go (see
            EngineOptions.touch_margin), and an object pressed on the face by the
            disturbance, touching no finger, has not left.
        object_mass: the freed object's mass [k2 s^2 / l^2], in (0, 10]; its
            moment of inertia is that of a uniform disc. Default 0.01: light
            enough that an unheld object leaves within a tenth of a second, heavy
            enough that the soft contacts' displacement under test_force stays
            near 1e-4 l.
        object_damping: the freed object's viscous drag on x and y [k2 s / l^2],
            in (0, 10] (on its turn: object_damping r^2 / 2). Default 0.1: it damps
            the slow mode of the light object between the soft fingers (without it
            the object sways between the compliant fingers for seconds), yet an
            unheld object under test_force still leaves at about 10 l/s.
    """

    grip_torque: float = 1.0
    close_time: float = 5.0
    settle_time: float = 1.0
    directions: int = 16
    residual_grip: float = 0.0
    force_preload: float = 100.0
    test_force: float = 1.0
    hold_distance: float = 0.01
    rigid_ramp_time: float = 0.5
    rigid_hold_time: float = 0.5
    max_force: float = 8.0
    force_rate: float = 1.0
    escape_distance: float = 2.0
    object_mass: float = 0.01
    close_speed: float = 0.5
    object_damping: float = 0.1
    release_distance: float = 0.05
    close_response: float = 0.05
    hold_mu: float | None = None

    def __post_init__(self):
        d = self.directions
        if isinstance(d, bool) or not isinstance(d, int) or not 12 <= d <= 360:
            raise ParameterError(f"GraspOptions.directions={d!r} is out of range; valid: an integer in [12, 360]")
        limits = {"grip_torque": 10.0, "close_time": 60.0, "settle_time": 60.0,
                  "test_force": 100.0, "hold_distance": 0.5, "rigid_ramp_time": 60.0, "rigid_hold_time": 60.0,
                  "max_force": 100.0, "force_rate": 100.0, "escape_distance": 10.0, "object_mass": 10.0,
                  "close_speed": 10.0, "object_damping": 10.0,
                  "release_distance": 1.0, "close_response": 1.0}
        for name, high in limits.items():
            object.__setattr__(self, name, _positive(name, getattr(self, name), 0.0, high))
        if self.hold_mu is not None:
            object.__setattr__(self, "hold_mu", _positive("hold_mu", self.hold_mu, 0.0, 10.0, low_open=False))
        object.__setattr__(self, "residual_grip", _positive("residual_grip", self.residual_grip, 0.0, 1.0,
                                                            low_open=False))
        object.__setattr__(self, "force_preload", _positive("force_preload", self.force_preload, 0.0, 1000.0,
                                                            low_open=False))

    def replace(self, **changes) -> "GraspOptions":
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return GraspOptions(**values)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def angles(self) -> np.ndarray:
        """The disturbance directions t_k = 2 pi k / directions [rad], (directions,)."""
        return 2.0 * np.pi * np.arange(self.directions) / self.directions


class HoldVerdict(str, enum.Enum):
    """The rigid hold's verdict: held in every direction with mu = 0 (form), else with the scenario's mu (force)."""

    FORM = "form"
    FORCE = "force"
    NONE = "none"


FACE = "face"  # the site of a contact with the robot face (ClosedContact.finger is None)


@dataclass(frozen=True)
class ClosedContact:
    """One contact on the object after the close, in the grasper frame.

    finger: the finger touching, or None for the robot face.
    site: 'link1', 'link2', 'tip' or 'face'.
    point: the contact point on the line model (x, y) [l].
    normal: the inward unit normal (x, y): the direction of the normal force on the object.
    force: the normal force [k2 / l], >= 0 (0 for a contact inside the touch band only).
    """

    finger: Finger | None
    site: str
    point: tuple[float, float]
    normal: tuple[float, float]
    force: float

    def to_json(self) -> dict:
        return {"finger": self.finger.value if self.finger else None, "site": self.site, "x": self.point[0],
                "y": self.point[1], "nx": self.normal[0], "ny": self.normal[1], "force": self.force}


@dataclass(frozen=True)
class ClosedFinger:
    """One finger after the close.

    theta1, theta2: joint deflections from the rest pose [rad] (the left finger's are its own, mirrored).
    gripping: the finger presses on the object (a contact with force > 0).
    at_range: a joint of the finger sits at the end of its range.
    """

    finger: Finger
    theta1: float
    theta2: float
    gripping: bool
    at_range: bool

    def to_json(self) -> dict:
        return {"finger": self.finger.value, "theta1_deg": math.degrees(self.theta1),
                "theta2_deg": math.degrees(self.theta2), "gripping": self.gripping, "at_range": self.at_range}


@dataclass(frozen=True)
class ClosedGrasp:
    """The state after the close (problem.md section 8.1).

    centre: the object's centre (x, y) in the grasper frame [l]; r: its radius [l].
    contacts: every contact on the object, both fingers and the face.
    push_ending: how the push under test ended (one of GRASPED_ENDINGS).
    travel: the robot's travel since the tested finger's first contact at the stop [l].
    fingers: (right, left) after the close.
    reached_stop: False where the base drive saturated (jam_force) before the push reached the stop; the
        grasp then starts where the robot could push no further.
    """

    centre: tuple[float, float]
    r: float
    contacts: tuple[ClosedContact, ...]
    push_ending: Ending
    travel: float
    fingers: tuple[ClosedFinger, ClosedFinger]
    reached_stop: bool = True

    def points(self) -> np.ndarray:
        """The contact points, (n, 2) [l]."""
        return np.array([c.point for c in self.contacts], dtype=float).reshape(-1, 2)

    def normals(self) -> np.ndarray:
        """The inward unit normals, (n, 2)."""
        return np.array([c.normal for c in self.contacts], dtype=float).reshape(-1, 2)

    def finger_contacts(self, finger: Finger) -> tuple[ClosedContact, ...]:
        return tuple(c for c in self.contacts if c.finger is finger)

    def to_json(self) -> dict:
        return {"centre": list(self.centre), "r": self.r, "push_ending": self.push_ending.value,
                "travel": self.travel, "reached_stop": self.reached_stop, "fingers": [f.to_json() for f in self.fingers],
                "contacts": [c.to_json() for c in self.contacts]}


@dataclass(frozen=True)
class HoldResult:
    """Both holds of one closed grasp (problem.md sections 8.2, 8.3), per direction (GraspOptions.angles).

    displacement_form, displacement_force: the centre's largest displacement [l]
        in the rigid hold with mu = 0 and with the scenario's mu.
    held_form, held_force: displacement < hold_distance, per direction.
    verdict: FORM if held_form everywhere, else FORCE if held_force everywhere, else NONE.
    strength: the compliant hold's force at which the object left [grip_torque / l],
        per direction; inf where it was held up to max_force.
    strength_min: min(strength) [grip_torque / l].
    """

    angles: tuple[float, ...]
    displacement_form: tuple[float, ...]
    displacement_force: tuple[float, ...]
    held_form: tuple[bool, ...]
    held_force: tuple[bool, ...]
    verdict: HoldVerdict
    strength: tuple[float, ...]
    strength_min: float

    def to_json(self) -> dict:
        fin = lambda v: v if math.isfinite(v) else None  # noqa: E731  (JSON has no inf: None = held to max_force)
        return {"verdict": self.verdict.value, "angles_deg": [math.degrees(a) for a in self.angles],
                "displacement_form": list(self.displacement_form), "displacement_force": list(self.displacement_force),
                "held_form": list(self.held_form), "held_force": list(self.held_force),
                "strength": [fin(s) for s in self.strength], "strength_min": fin(self.strength_min)}


def verdict_of(held_form, held_force) -> HoldVerdict:
    """The rigid verdict from the per-direction holds (problem.md section 8.2)."""
    if all(held_form):
        return HoldVerdict.FORM
    return HoldVerdict.FORCE if all(held_force) else HoldVerdict.NONE


@dataclass(frozen=True)
class GraspResult:
    """One grasp test: the push it starts from, the close and the holds.

    design, obj, scenario: the trial's parameters; finger: the finger under test.
    push_ending: how its push ended; capture: its contacts at the end of the push
        (the readings of problem.md section 3 judge these).
    closed, hold: None when status is ERROR (message says why).
    """

    design: object
    obj: object
    scenario: object
    finger: Finger
    push_ending: Ending
    capture: tuple[ContactPoint, ...]
    closed: ClosedGrasp | None
    hold: HoldResult | None
    options: GraspOptions
    status: Status = Status.OK
    message: str = ""

    def to_json(self) -> dict:
        return {"finger": self.finger.value, "push_ending": self.push_ending.value, "status": self.status.value,
                "message": self.message, "capture": [c.to_json() for c in self.capture],
                "closed": self.closed.to_json() if self.closed else None,
                "hold": self.hold.to_json() if self.hold else None, "options": self.options.as_dict()}
