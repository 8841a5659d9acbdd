"""The engine's close (problem.md section 8.2) where one finger meets nothing.

An outer push of the paper's optimum (xc 1.1: the right finger pushed to its
deflection limit, the left one never touched) is closed. The left finger turns
inward until its joints reach their range ends (link 1 upright, link 2 folded
to FOLD_MIN from link 1) and rests there: a valid closed state with no contact
on that finger, never an engine error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from compliant_grasp.models import EngineOptions, Ending, Finger, FingerDesign, GraspObject, GraspOptions, Scenario
from compliant_grasp.models.grasp_mjcf import A1_MAX, FOLD_MIN
from compliant_grasp.sim import run_trials
from compliant_grasp.sim import grasp_phases as phases
from compliant_grasp.sim.grasp import _grasps_of

ENGINE = EngineOptions()
OPTIONS = GraspOptions()
DESIGN = FingerDesign(25, 45, 0.1)
RANGE_TOL = math.radians(0.5)  # the soft joint limit gives a little under the grip torque


@pytest.fixture(scope="module")
def outer_close():
    (trial,) = [t for group in run_trials([(DESIGN, GraspObject(0.9, 1.1), Scenario())], ENGINE) for t in group]
    assert trial.right.ending is Ending.DEFLECTION_LIMIT and trial.left.ending is Ending.NO_CONTACT
    ((finger, grasp),) = _grasps_of(trial, ENGINE)
    assert finger is Finger.RIGHT
    theta, cy, err_push = phases.push_to_stop([grasp], ENGINE)
    trace: list = []
    closed, sensed, adr, err_close = phases.close([grasp], theta, cy, ENGINE, OPTIONS, trace=trace)
    return grasp, theta[0], closed[0], sensed[0], adr, err_push[0], err_close[0], trace


def test_a_finger_that_meets_nothing_rests_at_its_range_end_without_an_error(outer_close):
    grasp, _, closed, sensed, adr, err_push, err_close = outer_close[:7]
    assert err_push == "" and err_close == ""
    a1 = DESIGN.phi1 + closed[2]
    bend = DESIGN.phi2 + closed[3]
    assert abs(a1 - A1_MAX) < RANGE_TOL
    assert abs(bend - (math.pi - FOLD_MIN)) < RANGE_TOL
    assert sensed[adr["left_link1_contact"]] <= 0 and sensed[adr["left_link2_contact"]] <= 0
    # the pushed finger still grips, and the range end is recorded on the finger that met nothing
    assert sensed[adr["right_link1_contact"]] > 0 or sensed[adr["right_link2_contact"]] > 0
    assert phases.at_range(DESIGN, closed, ENGINE.limit_tol)[1]


def test_link1_never_passes_its_inward_stop_in_the_close(outer_close):
    trace = outer_close[7]
    model = phases.phase_model(DESIGN, 0.9, Scenario(), ENGINE, OPTIONS, "close")
    q1 = [int(model.joint(f"{f}_joint1").qposadr[0]) for f in ("right", "left")]
    a1 = DESIGN.phi1 + np.array([q[0, q1] for q, _ in trace])
    assert a1.max() < A1_MAX + RANGE_TOL
    # at rest at the end: the last step moves no joint
    last = np.array([trace[-1][0][0, q1], trace[-2][0][0, q1]])
    assert np.abs(np.diff(last, axis=0)).max() / ENGINE.timestep < phases.SETTLED_SPEED
