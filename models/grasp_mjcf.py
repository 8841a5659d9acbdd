"""The MuJoCo models of the grasp test (problem.md section 8), edited from the two-finger push model.

All three are in the grasper frame at the stop: the base is fixed at the
origin (no base joint, no base drive), and both fingers are the push model's.

- ``close``: the object is the push model's fixed (mocap) body; every finger
  joint carries a motor, joint 1's range ends inward at ``A1_MAX`` (link 1
  upright, at the robot face's normal) and joint 2 gets a range (link 2
  folds onto link 1 no closer than ``FOLD_MIN``). The actuator in series with each joint's
  spring winds the spring's rest angle so that the link gets grip_torque:
  the close model leaves the spring out (stiffness 0) and applies the torque
  itself, through a joint damping of grip_torque / close_speed, so a joint
  that meets nothing turns at close_speed and one that is stopped presses
  with grip_torque.
- ``compliant``: the push model's springs, a motor on every joint (a torque
  ``u`` on a joint of stiffness k moves its spring's rest angle by ``u / k``),
  the same joint ranges, and the object freed in the plane (slide x,
  slide y, hinge z) and pushed by two force motors at its centre
  (``object_fx``, ``object_fy``).
- ``rigid``: the object freed as in ``compliant``; the fingers have no joints,
  so they are welded: each link's angle is its body's orientation
  (``body_quat``), set per simulation. ``friction=0`` gives frictionless
  (condim 1) contacts, for the form-closure hold.

Joint coordinates are those of :mod:`.mjcf`: deflections from the rest pose,
positive inward on both fingers. The object's joint coordinates are its
centre (x, y) [l] and its turn [rad].
"""

from __future__ import annotations

import math

import mujoco

from .grasp import GraspOptions
from .mjcf import build_spec
from .outcomes import Finger
from .params import EngineOptions, FingerDesign, GraspObject, Scenario

FINGERS = (Finger.RIGHT, Finger.LEFT)
FOLD_MIN = math.radians(10.0)  # joint 2's range ends where link 2 folds to 10 deg from link 1
A1_MAX = math.pi / 2  # joint 1's range ends inward where link 1 stands upright, at the robot face's normal
PHASES = ("close", "compliant", "rigid")
OBJECT_JOINTS = ("object_x", "object_y", "object_turn")


def grasp_spec(design: FingerDesign, r: float, scenario: Scenario, engine: EngineOptions, grasp: GraspOptions,
               phase: str, friction: float | None = None) -> mujoco.MjSpec:
    """The MjSpec of one phase of the grasp test for a design and radius (the object's place is state).

    friction: the contacts' mu (default: the scenario's); 0 gives frictionless contacts.
    """
    if phase not in PHASES:
        raise ValueError(f"phase={phase!r}; valid: {', '.join(PHASES)}")
    spec = build_spec(design, GraspObject(r, 0.0), scenario, engine, fingers=FINGERS, object_y=0.0,
                      name=f"compliant_grasp_{phase}")
    spec.comment += (f" Grasp test, phase {phase} (problem.md section 8): base fixed at the origin;"
                     f" {'object fixed' if phase == 'close' else 'object free in the plane'};"
                     f" {'fingers welded' if phase == 'rigid' else 'finger joints driven by series motors'}.\n")
    _fix_base(spec)
    if phase == "rigid":
        for f in FINGERS:
            for j in (1, 2):
                spec.delete(spec.joint(f"{f.value}_joint{j}"))
        for a in [a for a in spec.actuators if a.name.endswith("_joint2_drive")]:
            spec.delete(a)
    else:
        _add_joint_motors(spec, design)
    if phase == "close":
        _torque_source(spec, grasp)
    if phase != "close":
        _free_object(spec, r, grasp)
    mu = scenario.mu if friction is None else float(friction)
    for pair in spec.pairs:
        pair.friction = [mu, mu, 0.0, 0.0, 0.0]
        if mu == 0.0:
            pair.condim = 1
    return spec


def _fix_base(spec: mujoco.MjSpec) -> None:
    """The robot stopped: no base joint, no base drive (the base is the world's, at the origin)."""
    spec.delete(spec.sensor("base_drive_force"))
    spec.delete(spec.actuator("base_drive"))
    spec.delete(spec.joint("base_slide"))


def _add_joint_motors(spec: mujoco.MjSpec, design: FingerDesign) -> None:
    """A torque motor on every finger joint (joint 2's exists), joint 1's inward stop and joint 2's range."""
    for f in FINGERS:
        s = f.value
        # a1 = phi1 + th1 from the deflection limit (link 1 on the face) to the stop at the face's normal
        spec.joint(f"{s}_joint1").range = [-design.phi1, A1_MAX - design.phi1]
        j2 = spec.joint(f"{s}_joint2")
        j2.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        # th2 from link 2 straight back along link 1's line (a2 - a1 = -pi + FOLD_MIN) to folded onto it
        j2.range = [-math.pi + FOLD_MIN - design.phi2, math.pi - FOLD_MIN - design.phi2]
        j2.solref_limit = list(spec.joint(f"{s}_joint1").solref_limit)
        j2.solimp_limit = list(spec.joint(f"{s}_joint1").solimp_limit)
        motor = spec.add_actuator(name=f"{s}_joint1_drive", target=f"{s}_joint1", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()


def _torque_source(spec: mujoco.MjSpec, grasp: GraspOptions) -> None:
    """The close's finger joints: no spring (the series actuator winds it to keep grip_torque on the link),
    damping grip_torque / close_speed, so that a joint driven by grip_torque turns freely at close_speed, and a
    rotor inertia that gives the joint's speed the time constant close_response."""
    for f in FINGERS:
        for j in (1, 2):
            joint = spec.joint(f"{f.value}_joint{j}")
            joint.stiffness = [0.0, 0.0, 0.0]
            damping = grasp.grip_torque / grasp.close_speed
            joint.damping = [damping, 0.0, 0.0]
            joint.armature = damping * grasp.close_response


def _free_object(spec: mujoco.MjSpec, r: float, grasp: GraspOptions) -> None:
    """The object body free in the plane (x, y, turn), with a force motor along x and y at its centre."""
    body = spec.body("object_body")
    body.mocap = False
    body.pos = [0.0, 0.0, 0.0]
    body.explicitinertial = True
    m = grasp.object_mass
    body.mass = m
    body.ipos = [0.0, 0.0, 0.0]
    body.inertia = [m * r * r / 4.0, m * r * r / 4.0, m * r * r / 2.0]  # a uniform disc about its axis (z)
    c = grasp.object_damping
    body.add_joint(name="object_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], damping=[c, 0, 0])
    body.add_joint(name="object_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0], damping=[c, 0, 0])
    body.add_joint(name="object_turn", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], damping=[c * r * r / 2, 0, 0])
    for axis in ("x", "y"):
        motor = spec.add_actuator(name=f"object_f{axis}", target=f"object_{axis}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()


def grasp_model(design: FingerDesign, r: float, scenario: Scenario, engine: EngineOptions, grasp: GraspOptions,
                phase: str, friction: float | None = None) -> mujoco.MjModel:
    """Compile :func:`grasp_spec`."""
    return grasp_spec(design, r, scenario, engine, grasp, phase, friction).compile()


def link_quats(design: FingerDesign, theta1: float, theta2: float) -> tuple[list[float], list[float]]:
    """The welded links' body orientations (link 1 in its finger's frame, link 2 in link 1's) at deflections theta."""
    a = design.phi1 + theta1
    b = design.phi2 + theta2
    return ([math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)], [math.cos(b / 2), 0.0, 0.0, math.sin(b / 2)])
