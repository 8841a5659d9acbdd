"""The outcome, contact-site and status vocabularies shared by both backends (problem.md section 4)."""

import enum


class Outcome(str, enum.Enum):
    """How a trial ended; exactly one per trial."""

    SUCCESS = "success"
    INCOMPLETE_CLOSURE = "incomplete_closure"
    DEFLECTION_LIMIT = "deflection_limit"
    RELEASED = "released"
    JAMMED = "jammed"
    NO_CONTACT = "no_contact"


class ContactSite(str, enum.Enum):
    """Where on a finger the object touches (the tip is link 2's far end)."""

    LINK1 = "link1"
    LINK2 = "link2"
    TIP = "tip"
    NONE = "none"


class ContactState(str, enum.Enum):
    """The contact state of a recorded path step (problem.md section 2)."""

    FREE = "free"  # before first contact or after release
    TIP_STICK = "tip_stick"
    TIP_SLIDE = "tip_slide"
    LINK2_ROLL = "link2_roll"  # rolling without slip along link 2
    LINK2_SLIDE = "link2_slide"
    LINK1_ROLL = "link1_roll"
    LINK1_SLIDE = "link1_slide"
    ACTUATE = "actuate"  # link-1 policy 'actuate': joint 2 driven inward, robot stopped
    TWO_POINT = "two_point"

    @property
    def site(self) -> ContactSite:
        """The contact site this state touches with (NONE for free, LINK2 for two-point's second link)."""
        return _STATE_SITE[self]


_STATE_SITE = {
    ContactState.FREE: ContactSite.NONE,
    ContactState.TIP_STICK: ContactSite.TIP,
    ContactState.TIP_SLIDE: ContactSite.TIP,
    ContactState.LINK2_ROLL: ContactSite.LINK2,
    ContactState.LINK2_SLIDE: ContactSite.LINK2,
    ContactState.LINK1_ROLL: ContactSite.LINK1,
    ContactState.LINK1_SLIDE: ContactSite.LINK1,
    ContactState.ACTUATE: ContactSite.LINK1,
    ContactState.TWO_POINT: ContactSite.LINK1,
}


class Status(str, enum.Enum):
    """Whether a trial ran cleanly; an error is never counted as a grasp outcome."""

    OK = "ok"
    ERROR = "error"


class Finger(str, enum.Enum):
    RIGHT = "right"
    LEFT = "left"
