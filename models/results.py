"""Frozen trial results shared by both backends, and how readings classify them.

A backend records each finger's push once, with how it ended (:class:`Ending`)
and its final contacts; the closure reading and the fingers option then only
classify that record (:func:`classify_finger`, :func:`combine_fingers`), so one
solve serves every reading.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from .closure import closure_holds
from .geometry import unwrap_beta
from .options import ClosureReading, FingersOption
from .outcomes import ContactSite, ContactState, Finger, Outcome, Status


class Ending(str, enum.Enum):
    """Why one finger's push stopped, before any closure reading is applied."""

    TWO_POINT = "two_point"  # classified by the closure reading: success or incomplete_closure
    DEFLECTION_LIMIT = "deflection_limit"  # a1 reached 0, or the touching object reached the face
    RELEASED = "released"
    JAMMED = "jammed"
    NO_CONTACT = "no_contact"


@dataclass(frozen=True)
class ContactPoint:
    """One contact at the end of a push, in the grasper frame at that step (base at the origin) [l].

    beta_rad is measured around the object's centre from -y, positive towards
    this finger's side (problem.md section 3), in [-90, 270) deg: a backend's
    raw angle is unwrapped here (:func:`.geometry.unwrap_beta`), so both
    backends' contacts are in the same window by construction.
    """

    site: ContactSite
    x: float
    y: float
    beta_rad: float

    def __post_init__(self):
        object.__setattr__(self, "beta_rad", unwrap_beta(self.beta_rad))

    @property
    def beta_deg(self) -> float:
        return math.degrees(self.beta_rad)

    def to_json(self) -> dict:
        return {"link": self.site.value, "x": self.x, "y": self.y, "beta_deg": self.beta_deg}


@dataclass(frozen=True)
class FingerPath:
    """A finger's recorded push, one entry per step (arrays of shape (n,)).

    y: robot travel since this finger's first contact [l].
    th1, th2: joint deflections [rad].
    state: ContactState values (strings) per step.
    px, py: the (first) contact point in the grasper frame of its step (base at the origin) [l] (NaN when free).
    fn, ft: normal and tangential contact force on the finger per unit k2 [1/l]:
        fn = F . n, ft = F . t, with n the unit normal from the object's centre to
        the contact and t = rot90(n) (counter-clockwise), so along a link ft > 0
        points along the link from its base joint to its far end. Both backends use
        this sign, in the right finger's frame (a left finger's ft is not mirrored).
    """

    y: np.ndarray
    th1: np.ndarray
    th2: np.ndarray
    state: tuple
    px: np.ndarray
    py: np.ndarray
    fn: np.ndarray
    ft: np.ndarray

    def __post_init__(self):
        n = len(self.y)
        for name in ("th1", "th2", "px", "py", "fn", "ft"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"FingerPath.{name} has shape {arr.shape}, expected ({n},)")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        y = np.asarray(self.y, dtype=float)
        y.setflags(write=False)
        object.__setattr__(self, "y", y)
        states = tuple(s if type(s) is ContactState else ContactState(s) for s in self.state)
        if len(states) != n:
            raise ValueError(f"FingerPath.state has {len(states)} entries, expected {n}")
        object.__setattr__(self, "state", states)

    @classmethod
    def empty(cls) -> "FingerPath":
        z = np.zeros(0)
        return cls(z, z, z, (), z, z, z, z)

    def __len__(self) -> int:
        return len(self.y)

    def state_at(self, y: float) -> ContactState:
        """The contact state at travel y (the last recorded step at or before y)."""
        if len(self) == 0 or y < self.y[0]:
            return ContactState.FREE
        return self.state[int(np.searchsorted(self.y, y, side="right")) - 1]


@dataclass(frozen=True)
class SnapEvent:
    """One jump of a finger whose equilibrium branch ended (problem.md section 2, item 4, ``jam_rule=snap``).

    travel: robot travel since this finger's first contact at the jump [l] (frozen during it).
    th1_before, th2_before: deflections where equilibrium was lost [rad].
    th1_after, th2_after: deflections where the finger came to rest [rad].
    landed: the contact state the push goes on in (FREE: the finger came to rest off the object).
    settled_travel: the travel where the finger was found at rest [l]: the engine's snap lasts while the
        push goes on (problem.md section 7.6); None for the analytic jump, at rest at ``travel``.
    """

    travel: float
    th1_before: float
    th2_before: float
    th1_after: float
    th2_after: float
    landed: ContactState
    settled_travel: float | None = None

    @property
    def rest_travel(self) -> float:
        """The travel of the configuration after the jump [l]."""
        return self.travel if self.settled_travel is None else self.settled_travel

    def to_json(self) -> dict:
        return {"travel": self.travel, "th1_before_deg": math.degrees(self.th1_before),
                "th2_before_deg": math.degrees(self.th2_before), "th1_after_deg": math.degrees(self.th1_after),
                "th2_after_deg": math.degrees(self.th2_after), "landed": self.landed.value,
                "settled_travel": self.rest_travel}


@dataclass(frozen=True)
class FingerResult:
    """One finger's push, independent of the closure reading.

    first_contact_yc: the object's centre height in the grasper frame at first
        contact [l] (the common clock of both fingers: the robot has advanced
        by ``first_contact_yc - yc`` when the centre is at yc); NaN without contact.
    travel: robot travel from first contact to the end [l].
    theta1, theta2: deflections at the end [rad].
    snaps: the push's jumps, in order of travel (empty under ``jam_rule=stop``).
    """

    finger: Finger
    ending: Ending
    first_contact: ContactSite
    first_contact_yc: float
    travel: float
    theta1: float
    theta2: float
    contacts: tuple[ContactPoint, ...]
    path: FingerPath = field(default_factory=FingerPath.empty, repr=False, compare=False)
    status: Status = Status.OK
    message: str = ""
    snaps: tuple[SnapEvent, ...] = ()

    def outcome(self, reading: ClosureReading, mu: float | None = None) -> Outcome | None:
        """The problem.md section 4 outcome under a closure reading (None for an engine error).

        mu: the scenario's friction coefficient, which the ``force`` reading needs.
        """
        if self.status is Status.ERROR:
            return None
        if self.ending is Ending.TWO_POINT:
            betas = [c.beta_rad for c in self.contacts]
            return Outcome.SUCCESS if closure_holds(betas, reading, mu) else Outcome.INCOMPLETE_CLOSURE
        return Outcome(self.ending.value)

    @property
    def end_yc(self) -> float:
        """Centre height at the end of the push [l] (NaN without contact)."""
        return self.first_contact_yc - self.travel


def _judged_at_stop(f: FingerResult, stop_yc: float, reading: ClosureReading, mu: float | None) -> Outcome | None:
    """A finger judged when the robot stops with the object's centre at stop_yc (common_stop).

    A finger whose push had already ended keeps its outcome; one still in a
    single contact has no form closure (incomplete_closure); one not yet
    touched is no_contact.
    """
    if f.status is Status.ERROR or f.ending is Ending.NO_CONTACT:
        return f.outcome(reading, mu)
    if f.end_yc >= stop_yc - 1e-12:
        return f.outcome(reading, mu)
    y = f.first_contact_yc - stop_yc
    if y < 0:
        return Outcome.NO_CONTACT
    return Outcome.NO_CONTACT if f.path.state_at(y) is ContactState.FREE else Outcome.INCOMPLETE_CLOSURE


def combine_fingers(right: FingerResult, left: FingerResult, reading: ClosureReading,
                    fingers: FingersOption, mu: float | None = None) -> tuple[Outcome | None, Finger]:
    """The trial outcome from both fingers, and the finger it is credited to (problem.md section 4).

    mu: the scenario's friction coefficient, which the ``force`` reading needs.

    Success if either finger succeeds (the right one first on a tie). Otherwise
    the failure of the finger that touched the object first (the larger
    first-contact centre height; right on a tie, or if neither touched). An
    engine error on either finger makes the trial an error (None).
    """
    if right.status is Status.ERROR:
        return None, Finger.RIGHT
    if left.status is Status.ERROR:
        return None, Finger.LEFT
    if fingers is FingersOption.COMMON_STOP:
        ended = [f for f in (right, left) if f.ending is not Ending.NO_CONTACT]
        stop_yc = max((f.end_yc for f in ended), default=math.nan)
        outcomes = {f.finger: _judged_at_stop(f, stop_yc, reading, mu) for f in (right, left)}
    else:
        outcomes = {f.finger: f.outcome(reading, mu) for f in (right, left)}
    for f in (Finger.RIGHT, Finger.LEFT):
        if outcomes[f] is Outcome.SUCCESS:
            return Outcome.SUCCESS, f
    touched = [f for f in (right, left) if f.ending is not Ending.NO_CONTACT]
    first = max(touched, key=lambda f: (f.first_contact_yc, f.finger is Finger.RIGHT), default=right)
    return outcomes[first.finger], first.finger


@dataclass(frozen=True)
class TrialResult:
    """One trial (design, object, scenario) of one backend: both fingers' pushes.

    The outcome is derived, under a reading, from the two finger results;
    ``outcome_under`` reclassifies without solving again.
    """

    backend: str
    design: object
    obj: object
    scenario: object
    right: FingerResult
    left: FingerResult
    reading: ClosureReading = ClosureReading(None)
    fingers: FingersOption = FingersOption.INDEPENDENT

    def outcome_under(self, reading: ClosureReading, fingers: FingersOption | None = None):
        """(outcome or None for an error, deciding finger) under another reading."""
        return combine_fingers(self.right, self.left, reading, fingers or self.fingers, self.scenario.mu)

    @property
    def outcome(self) -> Outcome | None:
        return self.outcome_under(self.reading)[0]

    @property
    def deciding(self) -> FingerResult:
        finger = self.outcome_under(self.reading)[1]
        return self.right if finger is Finger.RIGHT else self.left

    @property
    def status(self) -> Status:
        return Status.ERROR if Status.ERROR in (self.right.status, self.left.status) else Status.OK

    @property
    def message(self) -> str:
        return "; ".join(f"{f.finger.value}: {f.message}" for f in (self.right, self.left) if f.message)

    def to_json(self) -> dict:
        """The CLI's ``trial --json`` object."""
        f = self.deciding
        outcome = self.outcome
        return {
            "backend": self.backend,
            "status": self.status.value,
            "message": self.message,
            "outcome": outcome.value if outcome is not None else None,
            "first_contact": f.first_contact.value,
            "finger": f.finger.value,
            "travel": f.travel,
            "theta1_deg": math.degrees(f.theta1),
            "theta2_deg": math.degrees(f.theta2),
            "contacts": [c.to_json() for c in f.contacts],
            "closure": self.reading.name,
            "fingers": self.fingers.value,
            "link1_policy": self.scenario.link1_policy.value,
        }


def actuate_reusable(push) -> bool:
    """Whether a ``push`` trial (a TrialResult or a stored one) is also its ``actuate`` trial.

    With ``link1_policy=actuate`` only a first contact on link 1 pushes
    differently (problem.md section 2, item 3), so a push trial in which neither
    finger first touches link 1 is the actuate trial too.
    """
    return ContactSite.LINK1 not in (push.right.first_contact, push.left.first_contact)
