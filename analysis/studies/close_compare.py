"""The analytic close against the engine's (problem.md section 8.7): the same pushed state, both closes compared.

For every engine grasp test of a store (the grasp study's rows, table ``grasps``),
:func:`compare_test` runs the analytic close (:func:`compliant_grasp.analysis.solver.close.close_grasp`)
from the state the engine's close started from and compares the closed
configurations:

- the closed joint angles of both fingers [deg];
- the contact sites: which (finger, site) pairs press on the object (force > 0);
- the rigid closure verdict of the grasp theory (:func:`compliant_grasp.models.grasp_theory.rigid_verdict`,
  all contacts, the face included, at the scenario's mu) on the analytic contacts against on the engine's.

The start: the object's centre where the engine's close held it; the finger
under test where its push ended (the row's push record); the other finger in
the state its own push reached at the same centre height, read from the
engine trial's stored path (float16 deflections, decimated), at rest where it
had not touched the object yet. Where the other finger's own push ended before
that height (the robot pushed it on), its end state is the start and the test
is marked ``start_beyond`` (the engine pushed it further than its path shows).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from compliant_grasp.models import GRASPED_ENDINGS, EngineOptions, Ending, Finger, GraspResult, ParameterError, Status
from compliant_grasp.models.grasp_theory import rigid_verdict

from compliant_grasp.analysis.solver import run_trial
from compliant_grasp.analysis.solver.close import TOUCH_GAP, FingerClose, close_grasp
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspRow, GraspTable

ANGLE_AGREE_DEG = 1.0  # two closed joint angles agree within this [deg]
# the analytic close lists the links within the engine's touch band as contacts, as the engine's close does
TOUCH_BAND = EngineOptions().touch_margin


@dataclass(frozen=True)
class CloseComparison:
    """One grasp test's closed state, engine against analytic.

    label: design, object, finger under test and its push ending.
    engine_deg, analytic_deg: (right th1, th2, left th1, th2) [deg].
    engine_sites, analytic_sites: the fingers' contacts as 'finger:site', sorted: the links within the engine's
        touch band (TOUCH_BAND) of the object, in both.
    engine_verdict, analytic_verdict: the closure LP's rigid verdict on each contact set (the face included);
        touching_verdict: on the analytic contacts that touch (TOUCH_GAP), without the touch band.
    endings: the analytic close's ending per finger (right, left); start_beyond: see the module.
    ambiguous: the analytic closes' steps (both fingers) at which more than one motion was admissible;
    rest_or_move: the fingers whose analytic close came to rest where a motion was admissible too.
    """

    label: str
    engine_deg: tuple[float, float, float, float]
    analytic_deg: tuple[float, float, float, float]
    engine_sites: tuple[str, ...]
    analytic_sites: tuple[str, ...]
    engine_verdict: str
    analytic_verdict: str
    touching_verdict: str
    endings: tuple[str, str]
    start_beyond: bool
    ambiguous: int = 0
    rest_or_move: int = 0

    @property
    def angle_diff_deg(self) -> float:
        """The largest closed-angle difference over both fingers' joints [deg]."""
        return max(abs(a - e) for a, e in zip(self.analytic_deg, self.engine_deg))

    @property
    def sites_agree(self) -> bool:
        return self.engine_sites == self.analytic_sites

    @property
    def verdicts_agree(self) -> bool:
        return self.engine_verdict == self.analytic_verdict

    @property
    def touching_agree(self) -> bool:
        return self.engine_verdict == self.touching_verdict


def _verdict(contacts, centre, r: float, mu: float) -> str:
    if not contacts:
        return "none"
    points = np.array([c.point for c in contacts], dtype=float).reshape(-1, 2)
    normals = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 2)
    return rigid_verdict(points, normals, centre, r, mu).value


def _sites(contacts) -> tuple[str, ...]:
    """The (finger, site) pairs of the fingers' contacts, sorted."""
    return tuple(sorted(f"{c.finger.value}:{c.site}" for c in contacts if c.finger is not None))


def touching(contacts, centre, r: float) -> tuple:
    """The contacts that touch the object (within the rigid TOUCH_GAP), the face included."""
    return tuple(c for c in contacts if c.finger is None
                 or math.hypot(c.point[0] - centre[0], c.point[1] - centre[1]) - r < TOUCH_GAP)


def other_start(push: dict, stored, finger: Finger, centre_y: float) -> tuple[tuple[float, float], bool]:
    """The other finger's deflections where the object's centre is at centre_y, and whether its push ended before.

    push: the row's push record of that finger; stored: the engine trial (with paths) or None.
    """
    if push["ending"] == "no_contact" or push["yc0"] is None:
        return (0.0, 0.0), False
    travel = push["yc0"] - centre_y
    if travel <= 0.0:
        return (0.0, 0.0), False
    if travel >= push["travel"]:
        return (push["th1"], push["th2"]), travel > push["travel"] + 1e-6
    path = (stored.right if finger is Finger.RIGHT else stored.left).path
    return (float(np.interp(travel, path.y, path.th1)), float(np.interp(travel, path.y, path.th2))), False


def engine_start(row: GraspRow, test: GraspResult, stored) -> tuple[dict, bool]:
    """Both fingers' deflections where the engine's close of test started ({Finger: (th1, th2)} [rad]) and whether
    the other finger was pushed beyond its own end (see the module)."""
    push = row.record["push"]
    other = Finger.LEFT if test.finger is Finger.RIGHT else Finger.RIGHT
    mine = push[test.finger.value]
    starts = {test.finger: (mine["th1"], mine["th2"])}
    starts[other], beyond = other_start(push[other.value], stored, other, test.closed.centre[1])
    return starts, beyond


def compare_closed(test: GraspResult, starts: dict, beyond: bool = False, centre=None) -> CloseComparison:
    """The analytic close from starts ({Finger: (th1, th2)} [rad]) against the engine's closed state of test.

    centre: the object's centre for the analytic close (default: where the engine's close held it).
    """
    cl = test.closed
    mu, grip = test.scenario.mu, test.options.grip_torque
    at = cl.centre if centre is None else centre
    closed, closes = close_grasp(test.design, cl.r, at, mu, grip, starts[Finger.RIGHT], starts[Finger.LEFT],
                                 cl.push_ending, cl.travel, TOUCH_BAND)
    deg = lambda fingers: tuple(math.degrees(v) for f in fingers for v in (f.theta1, f.theta2))  # noqa: E731
    d = test.design
    label = (f"{d.phi1_deg:g}/{d.phi2_deg:g} k1/k2 {d.k_ratio:g} r {test.obj.r:g} xc {test.obj.xc:g} "
             f"{test.finger.value} {test.push_ending.value}")
    rigid = touching(closed.contacts, at, cl.r)
    return CloseComparison(label, deg(cl.fingers), deg(closed.fingers), _sites(cl.contacts), _sites(closed.contacts),
                           _verdict(cl.contacts, cl.centre, cl.r, mu), _verdict(closed.contacts, at, cl.r, mu),
                           _verdict(rigid, at, cl.r, mu), tuple(c.ending for c in closes), beyond,
                           sum(c.ambiguous for c in closes), sum(c.rest_or_move for c in closes))


def compare_test(row: GraspRow, test: GraspResult, stored) -> CloseComparison:
    """The analytic close of one engine grasp test from the engine's start, compared with the engine's close."""
    starts, beyond = engine_start(row, test, stored)
    return compare_closed(test, starts, beyond)


def _path_start(f, centre_y: float) -> tuple[tuple[float, float], bool]:
    """An analytic finger's deflections where the centre is at centre_y, and whether its push ended before."""
    if f.ending is Ending.NO_CONTACT or not math.isfinite(f.first_contact_yc):
        return (0.0, 0.0), False
    travel = f.first_contact_yc - centre_y
    if travel <= 0.0:
        return (0.0, 0.0), False
    if travel >= f.travel or len(f.path) == 0:
        return (f.theta1, f.theta2), travel > f.travel + 1e-6
    return (float(np.interp(travel, f.path.y, f.path.th1)), float(np.interp(travel, f.path.y, f.path.th2))), False


def compare_pipeline(test: GraspResult) -> CloseComparison | None:
    """The analytic push and close of the test's trial against the engine's whole grasp: the analytic push of the
    finger under test sets the stop (its own end) and both starts; None where that push ends in no grasp."""
    trial = run_trial(test.design, test.obj, test.scenario)
    mine, other = (trial.right, trial.left) if test.finger is Finger.RIGHT else (trial.left, trial.right)
    if mine.status is not Status.OK or mine.ending not in GRASPED_ENDINGS:
        return None
    stop = mine.end_yc
    starts = {test.finger: (mine.theta1, mine.theta2)}
    starts[other.finger], beyond = _path_start(other, stop)
    return compare_closed(test, starts, beyond, (test.obj.xc, stop))


def compare_store(store: ResultStore, stop_rule: str = "push_end", progress=None,
                  pipeline: bool = False) -> list[CloseComparison]:
    """compare_test on every engine grasp test of the store's grasps table with a closed state (pipeline: instead
    compare_pipeline, the analytic push and close, on those whose analytic push ends in a grasp)."""
    out = []
    rows = [r for r in GraspTable(store).rows(stop_rule) if r.ok and r.tested]
    for i, row in enumerate(rows):
        stored = None if pipeline else store.get(row.trial_key)
        for test in row.tests():
            if test.status is Status.OK and test.closed is not None:
                found = compare_pipeline(test) if pipeline else compare_test(row, test, stored)
                if found is not None:
                    out.append(found)
        if progress is not None:
            progress(i + 1, len(rows))
    return out


@dataclass(frozen=True)
class CloseSummary:
    """The comparison's figures over a set of grasp tests."""

    tests: int
    angles_within: int
    median_diff_deg: float
    max_diff_deg: float
    sites_agree: int
    verdicts_agree: int
    touching_agree: int
    verdict_pairs: dict
    endings: dict
    start_beyond: int
    ambiguous: int
    rest_or_move: int
    rest_or_move_agree: int


def summarise(found: Sequence[CloseComparison]) -> CloseSummary:
    diffs = [c.angle_diff_deg for c in found]
    pairs: dict = {}
    endings: dict = {}
    for c in found:
        key = f"{c.engine_verdict}->{c.analytic_verdict}"
        pairs[key] = pairs.get(key, 0) + 1
        for e in c.endings:
            endings[e] = endings.get(e, 0) + 1
    return CloseSummary(len(found), sum(d <= ANGLE_AGREE_DEG for d in diffs),
                        float(np.median(diffs)) if diffs else math.nan, max(diffs, default=math.nan),
                        sum(c.sites_agree for c in found), sum(c.verdicts_agree for c in found),
                        sum(c.touching_agree for c in found),
                        dict(sorted(pairs.items())), dict(sorted(endings.items())), sum(c.start_beyond for c in found),
                        sum(c.ambiguous > 0 for c in found), sum(c.rest_or_move > 0 for c in found),
                        sum(c.rest_or_move > 0 and c.angle_diff_deg <= ANGLE_AGREE_DEG for c in found))


def summary_text(s: CloseSummary) -> str:
    share = lambda n: f"{n} of {s.tests} ({100.0 * n / max(s.tests, 1):.0f} %)"  # noqa: E731
    return "\n".join([
        f"grasp tests compared: {s.tests} (other finger pushed beyond its own end: {s.start_beyond})",
        f"closed angles within {ANGLE_AGREE_DEG:g} deg on all four joints: {share(s.angles_within)}; largest"
        f" difference per test: median {s.median_diff_deg:.3g} deg, max {s.max_diff_deg:.3g} deg",
        f"contact sites (finger, link or tip; within the touch band {TOUCH_BAND:g} l) equal: {share(s.sites_agree)}",
        f"closure LP verdict equal: {share(s.verdicts_agree)} (engine->analytic: "
        + ", ".join(f"{k} {v}" for k, v in s.verdict_pairs.items()) + ")",
        f"closure LP verdict equal on the analytic contacts that touch (no band): {share(s.touching_agree)}",
        "analytic close endings (per finger): " + ", ".join(f"{k} {v}" for k, v in s.endings.items())
        + f"; tests with a step where more than one motion was admissible: {s.ambiguous}; tests with a finger at"
        f" rest where a motion was admissible too: {s.rest_or_move} ({s.rest_or_move_agree} of them within"
        f" {ANGLE_AGREE_DEG:g} deg of the engine)",
    ])


def close_study(store: ResultStore, progress=None) -> tuple[dict, str]:
    """Both comparisons on every grasp test of the store: from the engine's start (compare_test) and the whole
    analytic grasp (compare_pipeline). Returns (JSON-ready data, the summaries' text).

    Raises ParameterError where the store holds no engine grasp test (a store the grasp study has not filled).
    """
    data, texts = {"angle_agree_deg": ANGLE_AGREE_DEG, "touch_band": TOUCH_BAND}, []
    for key, pipeline, title in (("engine_start", False, "the analytic close from the engine's pushed state"),
                                 ("analytic_push", True, "the analytic push and close (the analytic stop and starts)")):
        found = compare_store(store, progress=progress, pipeline=pipeline)
        if not found and not pipeline:
            raise ParameterError(f"--store {store.path}: holds no engine grasp test; valid: a store the grasp "
                                 "study (compliant-grasp grasp) has written")
        s = summarise(found)
        data[key] = {"summary": asdict(s), "tests": [dict(asdict(c), angle_diff_deg=c.angle_diff_deg,
                                                          sites_agree=c.sites_agree, verdicts_agree=c.verdicts_agree)
                                                     for c in found]}
        texts.append(f"{title}, against the engine's close:\n{summary_text(s)}")
    return data, "\n".join(texts)


__all__ = ["ANGLE_AGREE_DEG", "TOUCH_BAND", "CloseComparison", "CloseSummary", "FingerClose", "compare_closed",
           "close_study", "compare_pipeline", "compare_store", "compare_test", "engine_start", "other_start", "summarise", "summary_text", "touching"]
