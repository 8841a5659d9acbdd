"""The domain both backends share: parameter types, options, outcomes, the closure test,
finger geometry, result types and the MJCF generator. Imports nothing of ours."""

from .backend import Backend, Spec
from .closure import closure_holds, mirrored_contacts
from .errors import CompliantGraspError, MissingDependencyError, ParameterError
from .face import BASE_LEVER_MAX, FACE_GAP_MAX, pressed_into_face
from .grasp_theory import (
    Closure, GraspTheory, critical_mu, disc_contacts, ferrari_canny, force_closed, form_closed, grasp_theory,
    rigid_verdict,
)
from .grid import PAPER_GRID, QUICK_GRID, SweepGrid, XcMax, grid_label, xc_max_from, xc_scan
from .geometry import contact_beta, link_angles, mirror_x, rest_reach, right_finger_points
from .options import EQUATOR, FORCE, TWO_POINT, ClosureReading, FingersOption, JamRule, Link1Policy
from .outcomes import ContactSite, ContactState, Finger, Outcome, Status
from .params import EngineOptions, FingerDesign, GraspObject, Scenario
from .queue import TrialQueue
from .scan_plan import SCAN_KINDS, EngineScan, Replay, replay
from .versioning import package_version, source_version
from .grasp import (
    FACE, GRASPED_ENDINGS, ClosedContact, ClosedFinger, ClosedGrasp, GraspOptions, GraspResult, HoldResult, HoldVerdict,
    verdict_of,
)
from .results import ContactPoint, Ending, FingerPath, FingerResult, SnapEvent, TrialResult, actuate_reusable, combine_fingers

__all__ = [
    "FACE", "GRASPED_ENDINGS", "ClosedContact", "ClosedFinger", "ClosedGrasp", "GraspOptions", "GraspResult",
    "HoldResult", "HoldVerdict", "verdict_of",
    "BASE_LEVER_MAX", "Backend", "FACE_GAP_MAX", "PAPER_GRID", "QUICK_GRID", "Spec", "grid_label", "pressed_into_face",
    "Closure", "ClosureReading", "CompliantGraspError", "FORCE", "GraspTheory", "critical_mu", "disc_contacts",
    "ferrari_canny", "force_closed", "form_closed", "grasp_theory", "mirrored_contacts", "rigid_verdict", "ContactPoint", "ContactSite", "ContactState",
    "EQUATOR", "Ending", "EngineOptions", "Finger", "FingerDesign", "FingerPath", "FingerResult",
    "FingersOption", "GraspObject", "JamRule", "Link1Policy", "MissingDependencyError", "Outcome", "ParameterError",
    "EngineScan", "Replay", "SCAN_KINDS", "replay", "Scenario", "SnapEvent", "Status", "SweepGrid", "TrialQueue", "XcMax", "xc_max_from", "xc_scan", "TWO_POINT", "TrialResult", "actuate_reusable", "closure_holds", "combine_fingers",
    "contact_beta", "package_version", "source_version", "link_angles", "mirror_x", "rest_reach", "right_finger_points",
]
