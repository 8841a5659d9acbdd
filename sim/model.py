"""Compiled single-finger models for the driver, and the sensor layout it reads.

The left finger at xc is the right finger at -xc (problem.md section 4: the object
is fixed and the base motion prescribed, so the fingers never interact), so
every engine simulation holds the right finger only, and one compiled model
per (design, r, scenario, engine) serves every xc: the object is a mocap body
whose place is part of the simulation state.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import mujoco

from compliant_grasp.models import EngineOptions, Finger, FingerDesign, GraspObject, Scenario, source_version
from compliant_grasp.models.mjcf import CONTACT_DIM, build_model

SIDE = Finger.RIGHT

# the files that decide an engine result (with models/): editing the bench or the convergence study keeps stored rows
RESULT_SOURCES = tuple(Path(__file__).resolve().parent / f for f in ("contacts.py", "detect.py", "driver.py", "model.py"))


def code_version() -> str:
    """The version stored with every engine row: the package version and a hash of :data:`RESULT_SOURCES`."""
    return source_version(RESULT_SOURCES)


@dataclass(frozen=True)
class Layout:
    """Where the driver finds what it reads, identical for every compiled model.

    drive_force: sensordata index of the base drive's force.
    link1, link2, face: sensordata start of each contact sensor (CONTACT_DIM values:
        found, force(3), dist, pos(3), normal(3), tangent(3)).
    base_q, j1_q, j2_q: qpos indices of base_slide, joint 1 and joint 2.
    base_u, motor_u: ctrl indices of the base drive and the joint-2 motor.
    """

    drive_force: int
    link1: int
    link2: int
    face: int
    base_q: int
    j1_q: int
    j2_q: int
    base_u: int
    motor_u: int


@functools.lru_cache(maxsize=4096)
def finger_model(design: FingerDesign, r: float, scenario: Scenario, engine: EngineOptions) -> mujoco.MjModel:
    """The right-finger model of one design and radius; the object's place is set per simulation."""
    return build_model(design, GraspObject(r, 0.0), scenario, engine, fingers=(SIDE,), object_y=0.0,
                       name="compliant_grasp_finger")


def layout(model: mujoco.MjModel) -> Layout:
    s = SIDE.value
    adr = lambda name: int(model.sensor(name).adr[0])  # noqa: E731
    for name in (f"{s}_link1_contact", f"{s}_link2_contact", "face_contact"):
        assert model.sensor(name).dim[0] == CONTACT_DIM
    return Layout(
        drive_force=adr("base_drive_force"), link1=adr(f"{s}_link1_contact"), link2=adr(f"{s}_link2_contact"),
        face=adr("face_contact"), base_q=int(model.joint("base_slide").qposadr[0]),
        j1_q=int(model.joint(f"{s}_joint1").qposadr[0]), j2_q=int(model.joint(f"{s}_joint2").qposadr[0]),
        base_u=int(model.actuator("base_drive").id), motor_u=int(model.actuator(f"{s}_joint2_drive").id),
    )
