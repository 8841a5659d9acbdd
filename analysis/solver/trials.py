"""The analytic quasi-static solver: one trial, one scan (the analytic backend's public entry points).

Each finger's push is solved once by the compiled kernel (:mod:`.kernel`); the
closure reading and the fingers option only classify the recorded pushes
(:mod:`compliant_grasp.models.results`), so one solve serves every reading.
The left finger at xc is the right finger at -xc, mirrored in the y axis.

Frames and units: lengths in link lengths, angles in radians, forces per unit
k2. Path points and contact points are in the grasper frame of their step (base
at the origin; the world frame translated by the travel), x mirrored for the
left finger.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from compliant_grasp.models import (
    TWO_POINT, ClosureReading, ContactPoint, ContactSite, Ending, Finger, FingerDesign,
    FingerPath, FingerResult, FingersOption, GraspObject, JamRule, Link1Policy, Outcome, ParameterError, Scenario,
    SnapEvent, Status, TrialResult, XcMax, xc_max_from, xc_scan,
)

from compliant_grasp.models.backend import Spec
from compliant_grasp.models.codes import ending_of, site_of, state_of, states_of

from . import kernel

BACKEND = "analytic"
NMAX = 20000  # recorded steps per push; a push needs a few hundred
SNAP_MAX = 64  # recorded jumps per push; more ends the push jammed (kernel.MSG_SNAP_CYCLE)


MESSAGES = {
    kernel.MSG_NONE: "",
    kernel.MSG_TWO_POINT: "two-point contact",
    kernel.MSG_A1_ZERO: "the finger reached the robot face (phi1 + th1 = 0)",
    kernel.MSG_A1_PI: "the finger curled onto the robot face (phi1 + th1 = 180 deg)",
    kernel.MSG_FACE: "the object, touching the finger, reached the robot face",
    kernel.MSG_FACE_AT_CONTACT: "the object reaches the robot face touching only link 1, which lies on it (phi1 = 0): nothing deflects",
    kernel.MSG_FN_ZERO: "released: the normal force fell to zero",
    kernel.MSG_PASSED: "released: the object passed the tip on the outside",
    kernel.MSG_NO_CONTINUATION: "jammed: no quasi-static state continues the path",
    kernel.MSG_CHATTER: "jammed: no contact state or friction direction continues the path",
    kernel.MSG_NO_CONTACT: "the object never touches the finger",
    kernel.MSG_FACE_FIRST: "the object reaches the robot face before touching the finger",
    kernel.MSG_STEP_LIMIT: f"the push needed more than {NMAX} steps or {20 * NMAX} tries",
    kernel.MSG_REVERSAL: "jammed: where the slip reverses, the contact can neither stick nor slide on",
    kernel.MSG_ACTUATED: "two-point contact by actuating joint 2 (link-1 policy 'actuate')",
    kernel.MSG_SNAP_BLOCKED: "jammed: the jump cannot leave: every admissible motion enters the object or violates "
                             "the friction cone",
    kernel.MSG_SNAP_ENDLESS: "jammed: the jump does not come to rest",
    kernel.MSG_SNAP_CYCLE: "jammed: the finger snaps again and again without the push advancing",
    kernel.MSG_SNAP_CLEAR: "released: the finger snapped back to its rest pose clear of the object",
    kernel.MSG_SNAP_AT_REST: "jammed: no quasi-static state continues the path from the rest pose, and a finger at "
                             "rest has nothing to snap with",
    kernel.MSG_SNAP_LIMIT: f"jammed: the push needed more than {SNAP_MAX} jumps",
    kernel.MSG_SNAP_STRAIGHT: "jammed: the finger rests where its knee is straight, and the contact states' "
                              "outward knee branch ends there",
    kernel.MSG_SNAP_KNEE: "jammed: the contact runs into the knee, where the force needed to advance grows "
                          "without bound",
}


@dataclass(frozen=True)
class SolverOptions:
    """Step-size control of the push.

    Every state is solved exactly at each step, so the step only decides how
    finely events are looked for; each event found is then located by bisection
    to 1e-12 in travel.

    Attributes:
        h_max: largest travel increment [l], > 0.
        dth_max_deg: largest change of th1 or th2 in one step [deg], > 0.
    """

    h_max: float = 0.01
    dth_max_deg: float = 1.0

    def __post_init__(self):
        for name in ("h_max", "dth_max_deg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ParameterError(f"SolverOptions.{name}={v!r} is out of range; valid: a finite number > 0")
        if self.h_max > 0.1:
            raise ParameterError(f"SolverOptions.h_max={self.h_max!r} is out of range; valid: 0 < h_max <= 0.1")

    def halved(self) -> "SolverOptions":
        """Both step limits halved: the step-size certification's comparison."""
        return SolverOptions(self.h_max / 2, self.dth_max_deg / 2)

    def as_dict(self) -> dict:
        return asdict(self)


DEFAULT_OPTIONS = SolverOptions()
SOLVER_OPTIONS = DEFAULT_OPTIONS.as_dict()  # the sweep stores these with every analytic row


class _Buffers:
    """Preallocated records, reused across pushes (a push copies out what it recorded)."""

    def __init__(self, nmax: int = NMAX):
        self.path = np.empty((nmax, kernel.NPATH))
        self.contacts = np.empty((2, kernel.NCONTACT))
        self.snaps = np.empty((SNAP_MAX, kernel.NSNAP))
        self.info = np.empty(kernel.NINFO)


_BUFFERS = None


def _buffers() -> _Buffers:
    global _BUFFERS
    if _BUFFERS is None:
        _BUFFERS = _Buffers()
    return _BUFFERS


def push_right(design: FingerDesign, r: float, xc: float, scenario: Scenario,
               options: SolverOptions = DEFAULT_OPTIONS, finger: Finger = Finger.RIGHT,
               path_pack: Callable[..., FingerPath] | None = None) -> FingerResult:
    """The right finger's push against an object of radius r [l] at xc [l]; finger=LEFT mirrors the record.

    For the left finger pass the object's -xc: the left finger at xc is the
    right finger at -xc, mirrored in the y axis. path_pack makes the path from the kernel's columns (y, th1,
    th2, state codes, px, py, fn, ft) as soon as the push is solved (a sweep's worker packs it for the store
    there); None makes the full FingerPath.
    """
    b = _buffers()
    p = kernel.params(design.phi1, design.phi2, design.k_ratio, float(r), float(xc), scenario.mu,
                      actuate=scenario.link1_policy is Link1Policy.ACTUATE, snap=scenario.jam_rule is JamRule.SNAP,
                      h_max=options.h_max, dth_max=math.radians(options.dth_max_deg))
    n = kernel.push(p, b.path, b.contacts, b.snaps, b.info)
    info = b.info
    code = int(info[kernel.I_ENDING])
    if n == 0 and code == kernel.END_NO_CONTACT:
        return _no_contact(finger, int(info[kernel.I_MESSAGE]))
    sign = -1.0 if finger is Finger.LEFT else 1.0
    message = MESSAGES[int(info[kernel.I_MESSAGE])]
    if code == kernel.END_ERROR and not message:  # the first contact's state has no solution
        message = "internal solver error: the contact state at first contact could not be solved"
    if design.degenerate and code != kernel.END_NO_CONTACT:
        message = f"{message} (degenerate design {design.degenerate}: tiny perturbations can change the outcome)"
    if code == kernel.END_ERROR:
        return FingerResult(finger, Ending.JAMMED, site_of(info[kernel.I_SITE]), float(info[kernel.I_YC0]),
                            float(info[kernel.I_TRAVEL]),
                            0.0, 0.0, (), FingerPath.empty(), Status.ERROR, message)
    rows = b.path[:n]
    path = path_pack(rows[:, kernel.PATH_Y], rows[:, kernel.PATH_TH1], rows[:, kernel.PATH_TH2],
                     rows[:, kernel.PATH_STATE], sign * rows[:, kernel.PATH_PX], rows[:, kernel.PATH_PY],
                     rows[:, kernel.PATH_FN], rows[:, kernel.PATH_FT]) if path_pack is not None else FingerPath(rows[:, kernel.PATH_Y].copy(), rows[:, kernel.PATH_TH1].copy(), rows[:, kernel.PATH_TH2].copy(),
                      states_of(rows[:, kernel.PATH_STATE]), sign * rows[:, kernel.PATH_PX],
                      rows[:, kernel.PATH_PY].copy(), rows[:, kernel.PATH_FN].copy(), rows[:, kernel.PATH_FT].copy())
    contacts = tuple(ContactPoint(site_of(c[kernel.C_SITE]), sign * float(c[kernel.C_X]), float(c[kernel.C_Y]),
                                  float(c[kernel.C_BETA]))
                     for c in b.contacts[: int(info[kernel.I_NCONTACTS])])
    return FingerResult(
        finger=finger, ending=ending_of(code), first_contact=site_of(info[kernel.I_SITE]),
        first_contact_yc=float(info[kernel.I_YC0]), travel=float(info[kernel.I_TRAVEL]),
        theta1=float(rows[-1, kernel.PATH_TH1]) if n else 0.0, theta2=float(rows[-1, kernel.PATH_TH2]) if n else 0.0,
        contacts=contacts, path=path, message=message, snaps=_snaps(b.snaps[: int(info[kernel.I_SNAPS])]),
    )


def _snaps(rows: np.ndarray) -> tuple[SnapEvent, ...]:
    """The kernel's jump records, shape (m, NSNAP): travel, th1, th2 before, th1, th2 after, landed state."""
    return tuple(SnapEvent(float(row[kernel.S_TRAVEL]), float(row[kernel.S_TH1_BEFORE]),
                           float(row[kernel.S_TH2_BEFORE]), float(row[kernel.S_TH1_AFTER]),
                           float(row[kernel.S_TH2_AFTER]), state_of(row[kernel.S_LANDED])) for row in rows)


@functools.cache
def _no_contact(finger: Finger, message: int) -> FingerResult:
    """The push of a finger the object never touches (shared: results are frozen)."""
    return FingerResult(finger, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, (),
                        FingerPath.empty(), message=MESSAGES[message])


def run_trial(design: FingerDesign, obj: GraspObject, scenario: Scenario, reading: ClosureReading = TWO_POINT,
              fingers: FingersOption = FingersOption.INDEPENDENT, options: SolverOptions | None = None,
              path_pack: Callable[..., FingerPath] | None = None) -> TrialResult:
    """One trial: both fingers' pushes (the left one as the right one at -xc) and how they combine; path_pack
    as in :func:`push_right`."""
    opts = options or DEFAULT_OPTIONS
    right = push_right(design, obj.r, obj.xc, scenario, opts, Finger.RIGHT, path_pack)
    left = push_right(design, obj.r, -obj.xc, scenario, opts, Finger.LEFT, path_pack)
    return TrialResult(BACKEND, design, obj, scenario, right, left, ClosureReading.parse(reading),
                       FingersOption.parse(fingers))


def run_trials(specs: Iterable[Spec], options: SolverOptions | None = None,
               path_pack: Callable[..., FingerPath] | None = None) -> Iterator[list[TrialResult]]:
    """Many trials under the default reading, each yielded as soon as it is solved (reclassify with outcome_under);
    path_pack as in :func:`push_right`."""
    for d, o, s in specs:
        yield [run_trial(d, o, s, options=options, path_pack=path_pack)]


def xc_max(design: FingerDesign, r: float, scenario: Scenario, reading: ClosureReading = TWO_POINT,
           fingers: FingersOption = FingersOption.INDEPENDENT, options: SolverOptions | None = None,
           step: float = 0.01) -> XcMax:
    """(xc)max per problem.md section 5: scan xc from outside in (pruned by geometry) to the first success."""
    reading = ClosureReading.parse(reading)
    fingers = FingersOption.parse(fingers)
    xcs, outcomes = [], []
    for xc in xc_scan(design, r, step):
        trial = run_trial(design, GraspObject(r, float(xc)), scenario, reading, fingers, options)
        xcs.append(float(xc))
        outcomes.append(trial.outcome)
        if trial.outcome is Outcome.SUCCESS:
            break
    return xc_max_from(xcs, outcomes, step)


def scan_trials(design: FingerDesign, r: float, scenario: Scenario,
                readings: Sequence[tuple[ClosureReading, FingersOption]] = ((TWO_POINT, FingersOption.INDEPENDENT),),
                options: SolverOptions | None = None, step: float = 0.01):
    """Scan xc from outside in until every (reading, fingers) pair has found its first success.

    Returns (trials, xcmaxes): the TrialResults solved, outermost first, and one
    XcMax per pair, in the order given.
    """
    pairs = [(ClosureReading.parse(c), FingersOption.parse(f)) for c, f in readings]
    trials = []
    done = [False] * len(pairs)
    for xc in xc_scan(design, r, step):
        t = run_trial(design, GraspObject(r, float(xc)), scenario, options=options)
        trials.append(t)
        for i, (c, f) in enumerate(pairs):
            if not done[i] and t.outcome_under(c, f)[0] is Outcome.SUCCESS:
                done[i] = True
        if all(done):
            break
    xcs = [t.obj.xc for t in trials]
    maxes = []
    for c, f in pairs:
        maxes.append(xc_max_from(xcs, [t.outcome_under(c, f)[0] for t in trials], step))
    return trials, maxes
