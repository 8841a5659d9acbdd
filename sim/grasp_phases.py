"""The grasp test's phases in the engine, each one batch of simulations (problem.md section 8).

:func:`push_to_stop` re-runs the push with both fingers up to the stop,
:func:`close` closes them on the fixed object,
:func:`rigid_hold` and :func:`compliant_hold` free the object and push it in
every direction. Each takes the grasps of one chunk and returns arrays with one
row per grasp (per grasp and direction for the holds) plus an error text per
grasp ('' when clean): an engine failure is a grasp error, never a result.
Every simulation is reset before it starts and reads only its own rows, so a
result does not depend on the chunk, the order or the thread count.
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from compliant_grasp.models import EngineOptions, FingerDesign, GraspObject, GraspOptions, Scenario
from compliant_grasp.models.grasp_mjcf import A1_MAX, FINGERS, FOLD_MIN, grasp_model, link_quats
from compliant_grasp.models.mjcf import build_model

JOINTS = tuple(f"{f.value}_joint{j}" for f in FINGERS for j in (1, 2))  # right j1, j2, left j1, j2
SETTLED_SPEED = 1e-3  # [rad/s]: the closed state is read only where every finger joint is this slow
SENSORS = tuple(f"{f.value}_{link}_contact" for f in FINGERS for link in ("link1", "link2")) + ("face_contact",)


@dataclass(frozen=True)
class Grasp:
    """One grasp to test: the trial's parameters and where the robot stops.

    y0: the object's centre height at the start of the push [l]; stop_yc: its
    centre height in the grasper frame where the push under test ended [l].
    """

    design: FingerDesign
    r: float
    xc: float
    scenario: Scenario
    y0: float
    stop_yc: float

    @property
    def key(self):
        return self.design, self.r, self.scenario


@functools.lru_cache(maxsize=256)
def push_model(design, r, scenario, engine) -> mujoco.MjModel:
    return build_model(design, GraspObject(r, 0.0), scenario, engine, fingers=FINGERS, object_y=0.0,
                       name="compliant_grasp_push2")


@functools.lru_cache(maxsize=256)
def phase_model(design, r, scenario, engine, grasp, phase, friction=None) -> mujoco.MjModel:
    return grasp_model(design, r, scenario, engine, grasp, phase, friction)


class _Batch:
    """One batch of simulations on per-simulation models, with the fields the phases read bound."""

    def __init__(self, models: Sequence[mujoco.MjModel], nthread: int):
        self.model = models[0]
        self.n = len(models)
        self.b = mjbatch.Batch(models[0], self.n, nthread)
        self.b.set_models(list(models))
        self.ids = np.arange(self.n, dtype=np.int32)
        self.b.reset(self.ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        for name in ("qpos", "qvel", "ctrl", "sensordata", "time"):
            setattr(self, name, self.b.bind(name))
        self.mocap = self.b.bind("mocap_pos") if self.model.nmocap else None
        self.error = [""] * self.n
        self.trace: list | None = None  # where given, every step appends (qpos, ctrl) of every simulation

    def q(self, joint: str) -> int:
        return int(self.model.joint(joint).qposadr[0])

    def v(self, joint: str) -> int:
        return int(self.model.joint(joint).dofadr[0])

    def u(self, actuator: str) -> int:
        return int(self.model.actuator(actuator).id)

    def s(self, sensor: str) -> int:
        return int(self.model.sensor(sensor).adr[0])

    def step(self, active: np.ndarray, nstep: int = 1) -> None:
        """Step the active simulations; a failing one is marked with its error and leaves active."""
        ids = self.ids[active]
        if ids.size == 0:
            return
        try:
            self.b.step(ids, nstep=nstep)
        except mjbatch.SimulationError as err:
            for i in err.ids:
                self.fail(int(i), f"MuJoCo error: {self.b.error(int(i))}")
                active[int(i)] = False
        warned = np.asarray(self.b.warning)[:, :, 0].sum(axis=1) > 0
        finite = np.isfinite(self.qpos).all(axis=1) & np.isfinite(self.qvel).all(axis=1)
        for i in np.flatnonzero(active & (warned | ~finite)):
            self.fail(int(i), "MuJoCo warning" if warned[i] else "non-finite state")
            active[i] = False
        if self.trace is not None:
            self.trace.append((self.qpos.copy(), self.ctrl.copy()))

    def fail(self, i: int, reason: str) -> None:
        if not self.error[i]:
            self.error[i] = reason

    def penetration(self) -> np.ndarray:
        """The deepest penetration of any finger or face contact per simulation [l], (n,)."""
        dists = [np.where(self.sensordata[:, self.s(s)] > 0, self.sensordata[:, self.s(s) + 4], 0.0)
                 for s in SENSORS]
        return np.maximum(0.0, -np.min(np.stack(dists, axis=1), axis=1))


def push_to_stop(grasps: Sequence[Grasp], engine: EngineOptions, nthread: int = 0, trace: list | None = None):
    """Push both fingers together to each grasp's stop: the centre at stop_yc, or the base drive saturated.

    Returns (joint deflections (n, 4) in JOINTS order [rad], the centre's height reached
    (n,) [l], errors). The fingers never meet and the object is fixed, so each finger's push is its own.
    """
    bt = _Batch([push_model(g.design, g.r, g.scenario, engine) for g in grasps], nthread)
    bt.trace = trace
    base_q, base_v, base_u = bt.q("base_slide"), bt.v("base_slide"), bt.u("base_drive")
    speed = np.array([g.scenario.push_speed for g in grasps])
    y0 = np.array([g.y0 for g in grasps])
    stop = np.array([g.stop_yc for g in grasps])
    bt.mocap[:, 0, :] = np.stack([[g.xc for g in grasps], y0, np.zeros(bt.n)], axis=1)
    bt.qvel[:, base_v] = speed
    bt.ctrl[:, base_u] = speed
    bt.b.forward(bt.ids)
    drive = bt.s("base_drive_force")
    t_max = 2.0 * (y0 - stop + engine.start_gap) / speed + 1.0
    active = np.ones(bt.n, dtype=bool)
    while active.any():
        bt.step(active)
        cy = y0 - bt.qpos[:, base_q]
        jammed = np.abs(bt.sensordata[:, drive]) >= (1 - 1e-9) * engine.jam_force
        late = bt.time > t_max
        for i in np.flatnonzero(active & late & (cy > stop)):
            bt.fail(int(i), "time limit reached before the stop: the base stopped advancing without jamming")
        pen = bt.penetration()
        for i in np.flatnonzero(active & (pen > engine.penetration_tol)):
            bt.fail(int(i), f"penetration beyond penetration_tol={engine.penetration_tol:g} l in the push to the stop")
        active &= ~((cy <= stop) | jammed | late | (pen > engine.penetration_tol))
    qs = [bt.q(j) for j in JOINTS]
    return bt.qpos[:, qs].copy(), y0 - bt.qpos[:, base_q], bt.error


def _ramp_steps(seconds: float, engine: EngineOptions) -> int:
    return max(1, int(round(seconds / engine.timestep)))


def close(grasps: Sequence[Grasp], theta, centre_y, engine: EngineOptions, options: GraspOptions,
          nthread: int = 0, trace: list | None = None):
    """Close both fingers on the fixed object: grip_torque on every joint, until every joint is at rest (on the
    object, or at the end of its range).

    Returns (closed deflections (n, 4), closed sensordata rows (n, nsensordata), the close model's sensor
    addresses by name, errors).
    """
    bt = _Batch([phase_model(g.design, g.r, g.scenario, engine, options, "close") for g in grasps], nthread)
    bt.trace = trace
    qs = [bt.q(j) for j in JOINTS]
    us = [bt.u(f"{j}_drive") for j in JOINTS]
    bt.qpos[:, qs] = theta
    # the push is a sequence of equilibria: the robot stops and the fingers start the close at rest
    bt.mocap[:, 0, :] = np.stack([[g.xc for g in grasps], centre_y, np.zeros(bt.n)], axis=1)
    bt.b.forward(bt.ids)
    active = np.ones(bt.n, dtype=bool)
    ramp, settle = _ramp_steps(options.close_time, engine), _ramp_steps(options.settle_time, engine)
    vs = [bt.v(j) for j in JOINTS]
    bt.ctrl[:, us] = options.grip_torque
    # judged at rest: after close_time + settle_time, on settle_time at a time while a joint still turns, up to a
    # further close_time (a joint that meets nothing reaches its range end within it)
    moving = active.copy()
    for steps in [ramp + settle] + [settle] * max(1, -(-ramp // settle)):
        for _ in range(steps):
            bt.step(moving)
        active &= ~np.asarray([bool(e) for e in bt.error])
        bt.b.forward(bt.ids)
        moving = active & (np.abs(bt.qvel[:, vs]).max(axis=1) > SETTLED_SPEED)
        if not moving.any():
            break
    for i in np.flatnonzero(moving):
        bt.fail(int(i), f"the close did not come to rest (a joint turns faster than {SETTLED_SPEED:g} rad/s)")
        active[i] = False
    # a link meeting the object at close_speed dents it for a few contact time constants: only the settled
    # state must respect penetration_tol
    for i in np.flatnonzero(active & (bt.penetration() > engine.penetration_tol)):
        bt.fail(int(i), f"penetration beyond penetration_tol={engine.penetration_tol:g} l at the end of the close")
        active[i] = False
    closed = bt.qpos[:, qs].copy()
    sensed = bt.sensordata.copy()
    names = {s: bt.s(s) for s in SENSORS}
    return closed, sensed, names, bt.error


def _directions(options: GraspOptions) -> np.ndarray:
    t = options.angles
    return np.stack([np.cos(t), np.sin(t)], axis=1)


def _welded(template: mujoco.MjModel, design: FingerDesign, theta: np.ndarray, dists: np.ndarray,
            residual: float, hold_distance: float) -> mujoco.MjModel:
    """A copy of a rigid-phase model with both fingers welded at deflections theta (JOINTS order) and the grip's
    preload removed: each contact pair's rest distance (its margin) is (1 - residual) x its closed penetration,
    so at the welded state a contact carries residual x its stored force and no gap opens."""
    m = copy.copy(template)
    for name, dist in zip(SENSORS, dists):
        pair = m.pair(name.replace("_contact", "_object")).id
        # above a share of 1 the rest distance lies outside the touching surface; capped at a tenth of
        # hold_distance, so that a strongly loaded contact's squeeze cannot itself move the object that far
        m.pair_margin[pair] = min((1.0 - residual) * min(0.0, float(dist)), hold_distance / 10.0)
    for f, (t1, t2) in zip(FINGERS, (theta[0:2], theta[2:4])):
        q1, q2 = link_quats(design, float(t1), float(t2))
        m.body_quat[m.body(f"{f.value}_link1").id] = q1
        m.body_quat[m.body(f"{f.value}_link2").id] = q2
    return m


def _free_start(bt: _Batch, centres: np.ndarray) -> tuple[int, int, list[int]]:
    ox, oy = bt.q("object_x"), bt.q("object_y")
    bt.qpos[:, ox] = centres[:, 0]
    bt.qpos[:, oy] = centres[:, 1]
    bt.qpos[:, bt.q("object_turn")] = 0.0
    return ox, oy, [bt.u("object_fx"), bt.u("object_fy")]


def rigid_hold(grasps: Sequence[Grasp], closed_theta, dists, centres, engine: EngineOptions,
               options: GraspOptions, frictionless: bool, nthread: int = 0):
    """The rigid hold: fingers welded at closed_theta (n, 4), each contact's preload kept at residual_grip
    (frictionless) or force_preload (dists: (n, 5) closed contact distances in SENSORS order [l], positive or
    0 where none), the object freed at centres
    (n, 2), left to settle for rigid_hold_time, then pushed by test_force (in grip_torque / l) ramped in every
    direction. Returns (the centre's largest displacement (n, directions) [l]: the settling drift, or the
    displacement from the settled place under the force, whichever is larger; errors per grasp)."""
    dirs = _directions(options)
    nd = len(dirs)
    models = []
    for g, th, ds in zip(grasps, closed_theta, dists):
        template = phase_model(g.design, g.r, g.scenario, engine, options, "rigid",
                               0.0 if frictionless else options.hold_mu)
        share = options.residual_grip if frictionless else options.force_preload
        models += [_welded(template, g.design, th, ds, share, options.hold_distance)] * nd
    bt = _Batch(models, nthread)
    c = np.repeat(np.asarray(centres, dtype=float), nd, axis=0)
    ox, oy, us = _free_start(bt, c)
    bt.b.forward(bt.ids)
    force = options.test_force * options.grip_torque * np.tile(dirs, (len(grasps), 1))
    active = np.ones(bt.n, dtype=bool)
    # the fixed object's contact forces need not balance: freed with a preload, it first settles where they do
    # (a drift beyond hold_distance is a grasp that cannot hold itself: held in no direction)
    for s in range(_ramp_steps(options.rigid_hold_time, engine)):
        bt.step(active)
    settled = np.stack([bt.qpos[:, ox], bt.qpos[:, oy]], axis=1)
    moved = np.hypot(settled[:, 0] - c[:, 0], settled[:, 1] - c[:, 1])
    ramp = _ramp_steps(options.rigid_ramp_time, engine)
    for s in range(ramp + _ramp_steps(options.rigid_hold_time, engine)):
        bt.ctrl[:, us] = force * min(1.0, (s + 1) / ramp)
        bt.step(active)
        moved = np.maximum(moved, np.hypot(bt.qpos[:, ox] - settled[:, 0], bt.qpos[:, oy] - settled[:, 1]))
    return moved.reshape(len(grasps), nd), _per_grasp(bt.error, nd)


def compliant_hold(grasps: Sequence[Grasp], closed_theta, centres, engine: EngineOptions, options: GraspOptions,
                   nthread: int = 0, trace: list | None = None):
    """The compliant hold: fingers as built, each joint's rest angle where the close wound it, the object freed at centres
    and pushed by a force ramped at force_rate in every direction until it leaves. Returns (the force at which
    it left (n, directions) [grip_torque / l], inf where it held to max_force; errors per grasp)."""
    dirs = _directions(options)
    nd = len(dirs)
    bt = _Batch([phase_model(g.design, g.r, g.scenario, engine, options, "compliant")
                 for g in grasps for _ in range(nd)], nthread)
    bt.trace = trace
    c = np.repeat(np.asarray(centres, dtype=float), nd, axis=0)
    ox, oy, us = _free_start(bt, c)
    bt.qpos[:, [bt.q(j) for j in JOINTS]] = np.repeat(np.asarray(closed_theta), nd, axis=0)
    # each series actuator holds the rest angle it wound to in the close: grip_torque on the link there
    k = np.array([[g.design.k1, g.design.k2, g.design.k1, g.design.k2] for g in grasps])
    bt.ctrl[:, [bt.u(f"{j}_drive") for j in JOINTS]] = np.repeat(k * closed_theta + options.grip_torque, nd, axis=0)
    bt.b.forward(bt.ids)
    unit = np.tile(dirs, (len(grasps), 1))
    finger_found = [bt.s(s) for s in SENSORS[:4]]
    strength = np.full(bt.n, math.inf)
    active = np.ones(bt.n, dtype=bool)
    steps = _ramp_steps(options.max_force / options.force_rate, engine)
    for s in range(steps):
        level = options.force_rate * (s + 1) * engine.timestep
        bt.ctrl[:, us] = unit * (level * options.grip_torque)
        bt.step(active)
        touching = (bt.sensordata[:, finger_found] > 0).any(axis=1)
        moved = np.hypot(bt.qpos[:, ox] - c[:, 0], bt.qpos[:, oy] - c[:, 1])
        left = active & ((~touching & (moved > options.release_distance)) | (moved > options.escape_distance))
        strength[left] = level
        active &= ~left
        if not active.any():
            break
    return strength.reshape(len(grasps), nd), _per_grasp(bt.error, nd)


def _per_grasp(errors: Sequence[str], nd: int) -> list[str]:
    """One error text per grasp: the first of its simulations' errors, with the direction index."""
    out = []
    for g in range(len(errors) // nd):
        bad = [(k, e) for k, e in enumerate(errors[g * nd:(g + 1) * nd]) if e]
        out.append(f"direction {bad[0][0]}: {bad[0][1]}" if bad else "")
    return out


def at_range(design: FingerDesign, theta: np.ndarray, tol: float) -> tuple[bool, bool]:
    """Whether a joint of the right / left finger sits at the end of its range (deflections in JOINTS order)."""
    out = []
    for t1, t2 in (theta[0:2], theta[2:4]):
        a1, bend = design.phi1 + t1, design.phi2 + t2
        out.append(bool(a1 <= tol or a1 >= A1_MAX - tol or bend >= math.pi - FOLD_MIN - tol
                        or bend <= -math.pi + FOLD_MIN + tol))
    return out[0], out[1]


__all__ = ["Grasp", "JOINTS", "SENSORS", "at_range", "close", "compliant_hold", "push_to_stop",
           "rigid_hold"]
