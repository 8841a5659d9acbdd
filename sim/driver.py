"""The quasi-static push in the engine, many finger pushes at once on ``mujoco.batch.Batch``.

A trial is two finger pushes: the right finger at xc and the left finger,
simulated as the right finger at -xc (mirror symmetry; the fingers never
interact). A push whose object geometry proves no contact (the line x = xc
misses the rest finger, :func:`models.approach.first_contact`) is not
simulated. Every other push starts with the object ``start_gap`` above its
first contact and the base already at the push speed. The batch is a pool of
slots: a slot takes the next waiting push as soon as its push ends, so the
batch stays full. Every control step (``check_every`` substeps) classifies
every running push from the contact sensors, in compiled code over the bound
arrays (:mod:`sim.detect`), and ends it at once when its outcome is decided:

- two-point contact: link 1 and link 2 (or the tip) touch the object (within
  ``touch_margin``, each having pressed on it at least once);
- deflection limit: ``a1 <= limit_tol`` (joint 1's soft range), or the object
  touches the face while touching the finger, or the base drive saturates while
  the object is pressed into the face through a link-1 contact running into the
  base joint (:func:`models.face.pressed_into_face`: the bounded drive stops just
  short of the face there, problem.md section 4);
- released: no contact for ``release_travel`` of travel after contact, or the
  object has passed the finger on the outside (it touches a link's outer side,
  or the tip beyond link 2's outer side: the capsules have an outer side, the
  line model has none);
- jammed: the base drive needs its force bound ``jam_force`` (it saturates; the
  gain makes a blocked base saturate it at any speed); with ``actuate``, the
  joint-2 motor needs more than ``jam_force`` torque;
- no contact: the object reaches the face without touching the finger.

Every ending carries a message saying why it ended, from one table indexed by
:class:`.endings.EngineEnding` (``ENDING_MESSAGES``).

Snaps (problem.md section 7.6): the engine's finger always behaves physically, so
where its equilibrium is lost it jumps by its own joint dynamics, whatever
``Scenario.jam_rule`` says (the option changes only the analytic solver; it is
part of the scenario, so of the store key, all the same). The driver sees the
jump: a joint turning faster than ``detect.SNAP_RATE_FACTOR`` times the push
speed while the contact is released or slipping opens a snap; it closes once
the finger has settled (both joint rates within ``detect.SETTLE_RATE_FACTOR``
times the push speed for ``detect.SETTLE_TIME_CONSTANTS`` relaxation time
constants), landing in the state of the forces averaged over that window, and
a jump of at least ``detect.SNAP_MIN_JUMP`` is recorded as a
:class:`models.SnapEvent` (``FingerResult.snaps``), with a path point where it
opens and where it closes.

Engine health: a non-finite state, a MuJoCo warning, a penetration beyond
``penetration_tol``, a travel beyond the scenario's travel limit or a simulated
time beyond the push's time bound ends the push with ``Status.ERROR`` and the
reason, never with an outcome.

Sensor values are those of the last substep's forward pass (one substep behind
qpos, as with ``mj_step``); the lag is ``push_speed * timestep`` of travel.
"""

from __future__ import annotations

import collections
import itertools
import math
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from compliant_grasp.models import (
    ContactPoint, ContactSite, EngineOptions, Ending, Finger, FingerDesign, FingerPath, FingerResult,
    Link1Policy, Scenario, SnapEvent, Status, TrialQueue, TrialResult, pressed_into_face,
)
from compliant_grasp.models.approach import first_contact
from compliant_grasp.models.backend import Spec
from compliant_grasp.models.codes import site_of, state_of, states_of

from . import detect
from .endings import RELEASE_TRAVEL, EngineEnding, ending_message
from .model import finger_model, layout
from .plain import PlainData

BACKEND = "engine"
PATH_TRAVEL = 0.005  # travel between two recorded path points of a push [l]
PATH_ROWS = 2000  # recorded path points per push, at most
SNAP_ROWS = 16  # recorded snaps per push, at most
MAX_SIMS = 2048  # simulations per batch
REFILL_SHARE = 32  # refill when 1/REFILL_SHARE of the slots (or every waiting push) are free
# makes the simulations of a batch from (template model, slots, threads): mujoco.batch.Batch by default; another
# engine implementation gives an object with the same interface (set_models, reset, forward, bind, warning, step,
# error), so that loading, detection and results stay this module's
BatchFactory = Callable[[mujoco.MjModel, int, int], object]
# makes a push's path from its recorded columns (y, th1, th2, state codes, px, py, fn, ft), in the batch loop as the
# push ends: a sweep passes the store's packing, so that its main process never holds, decimates or compresses a
# whole path; None makes the full FingerPath
PathPack = Callable[..., FingerPath]


@dataclass
class _Push:
    """One finger push to simulate: the right finger with the object centre at x."""

    trial: int
    finger: Finger
    design: FingerDesign
    r: float
    x: float
    scenario: Scenario
    y0: float  # the object's centre height at time 0 [l]


def _no_contact(finger: Finger, engine: EngineOptions, design: FingerDesign) -> FingerResult:
    ending, message = ending_message(EngineEnding.NEVER_TOUCHES, engine, design)
    return FingerResult(finger, ending, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, (), message=message)


class _Slots:
    """A batch of simulation slots, each running one push at a time and refilled as pushes end.

    Keeping the batch full keeps each control step's compiled decision
    (:func:`sim.detect.decide`) amortised over many simulations. A slot is
    reset before it takes a new push, so a push's result does not depend on its
    slot, its neighbours or the thread count (bit-identical to a plain loop, tested).
    """

    def __init__(self, nsim: int, template: mujoco.MjModel, engine: EngineOptions, nthread: int, plain: bool = False,
                 batch: BatchFactory | None = None, path_pack: PathPack | None = None):
        self.engine, self.path_pack = engine, path_pack
        lay = self.lay = layout(template)
        if batch is not None:
            self.batch = batch(template, nsim, nthread)
        else:
            self.batch = PlainData(template) if plain else mjbatch.Batch(template, nsim, nthread)
        self.models = [template] * nsim
        self.pushes: list[_Push | None] = [None] * nsim
        b = self.batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.time, self.mocap = b.bind("time"), b.bind("mocap_pos")
        self.sensordata = b.bind("sensordata")
        self.lay_codes = np.array([lay.link1, lay.link2, lay.face, lay.j1_q, lay.j2_q, lay.base_q, lay.drive_force,
                                   lay.base_u, lay.motor_u], dtype=np.int64)
        self.limits = np.array([engine.limit_tol, engine.jam_force, engine.penetration_tol, RELEASE_TRAVEL,
                                engine.max_joint_speed, detect.SETTLE_TIME_CONSTANTS * math.sqrt(engine.joint_inertia)])
        self.push = np.zeros((detect.PUSH_SIZE, nsim))
        self.mem = np.zeros((detect.MEM_SIZE, nsim))
        self.flags = np.zeros((detect.FLAGS_SIZE, nsim), dtype=np.int64)
        self.flags[detect.PHASE] = detect.DONE
        self.final = np.zeros((nsim, detect.FINAL_SIZE))
        self.path = np.empty((nsim, PATH_ROWS, 8))  # rows below npath are meaningful; pages fill as used
        self.npath = np.zeros(nsim, dtype=np.int64)
        self.snaps = np.zeros((nsim, SNAP_ROWS, detect.SNAP_SIZE))
        self.nsnaps = np.zeros(nsim, dtype=np.int64)
        self.ended = np.zeros(nsim, dtype=np.int64)
        self.error = [""] * nsim
        self.steps = 0  # substeps simulated, all simulations together
        self.step_s = 0.0  # wall time in the batch's step calls [s]

    def free(self) -> np.ndarray:
        return np.flatnonzero(self.flags[detect.PHASE] == detect.DONE)

    def load(self, slots: Sequence[int], pushes: Sequence[_Push]) -> None:
        """Start the given pushes in the given free slots: reset, place the object, set the base moving."""
        e, d = self.engine, detect
        slots = np.asarray(slots, dtype=np.int64)
        for s, p in zip(slots, pushes):
            self.pushes[s] = p
            self.models[s] = finger_model(p.design, p.r, p.scenario, e)
            actuates = p.scenario.link1_policy is Link1Policy.ACTUATE
            self.push[:, s] = (p.design.phi1, p.design.phi2, p.design.k2, p.r, p.x, p.y0, p.scenario.mu,
                               p.scenario.push_speed, p.scenario.travel_limit, float(actuates),
                               _time_limit(p, e, actuates))
            per_check = p.scenario.push_speed * e.timestep * e.check_every
            self.flags[d.PATH_EVERY, s] = max(1, int(round(PATH_TRAVEL / per_check)))
            self.error[s] = ""
        self.batch.set_models(self.models)
        ids = slots.astype(np.int32)
        self.batch.reset(ids)
        self.mocap[slots, 0, :] = np.stack([self.push[d.X, slots], self.push[d.Y0, slots], np.zeros(slots.size)], axis=1)
        self.qvel[slots, self.lay.base_q] = self.push[d.SPEED, slots]
        self.ctrl[slots, self.lay.base_u] = self.push[d.SPEED, slots]
        self.batch.forward(ids)
        self.mem[:, slots] = 0.0
        self.mem[d.Y_FIRST, slots] = np.nan
        self.mem[d.LEVER_REF, slots] = np.nan
        for row, value in ((d.PHASE, d.APPROACH), (d.PRESSED1, 0), (d.PRESSED2, 0), (d.AGE, 0), (d.SITE, -1),
                           (d.OUTCOME, -1), (d.WHY, -1), (d.SNAPPING, 0)):
            self.flags[row, slots] = value
        self.npath[slots] = 0
        self.nsnaps[slots] = 0

    def step(self) -> list[int]:
        """One control step of every running slot; the slots whose push ended at it."""
        e = self.engine
        ids = np.flatnonzero(self.flags[detect.PHASE] != detect.DONE)
        if ids.size == 0:
            return []
        self.steps += ids.size * e.check_every
        failed = []
        t = time.perf_counter()
        try:
            self.batch.step(ids.astype(np.int32), nstep=e.check_every)
        except mjbatch.SimulationError as err:
            for i in err.ids:
                self._fail(int(i), f"MuJoCo error: {self.batch.error(int(i))}")
                failed.append(int(i))
            ids = ids[self.flags[detect.PHASE, ids] != detect.DONE]
        self.step_s += time.perf_counter() - t
        k = detect.decide(ids, self.sensordata, self.qpos, self.qvel, self.ctrl, self.time, self.batch.warning,
                          self.lay_codes, self.limits, self.push, self.mem, self.flags, self.path, self.npath,
                          self.final, self.ended, self.snaps, self.nsnaps)
        ended = [int(i) for i in self.ended[:k]]
        for i in ended:
            code = int(self.flags[detect.OUTCOME, i])
            if code >= detect.ERROR_BASE:
                why = detect.ERRORS[code - detect.ERROR_BASE].format(pen=e.penetration_tol, speed=e.max_joint_speed)
                warned = self._warnings(i)
                self.error[i] = why + (f" (warnings: {warned})" if warned else "")
        return failed + ended

    def _fail(self, i: int, reason: str) -> None:
        self.flags[detect.PHASE, i] = detect.DONE
        self.error[i] = reason

    def _warnings(self, i: int) -> str:
        counts = self.batch.warning[i, :, 0]
        return ", ".join(f"{mujoco.mjtWarning(k).name}={int(v)}" for k, v in enumerate(counts) if v)

    def result(self, i: int) -> FingerResult:
        """Slot i's finished push, copied out: the slot takes another push next."""
        p, d = self.pushes[i], detect
        sign = 1.0 if p.finger is Finger.RIGHT else -1.0
        rows = self.path[i, :self.npath[i]]
        if self.path_pack is not None:
            path = self.path_pack(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], sign * rows[:, 4], rows[:, 5],
                                  rows[:, 6], rows[:, 7])
        else:
            rows = rows.copy()
            path = FingerPath(rows[:, 0], rows[:, 1], rows[:, 2], states_of(rows[:, 3]),
                              sign * rows[:, 4], rows[:, 5], rows[:, 6], rows[:, 7])
        site = int(self.flags[d.SITE, i])
        first = site_of(site) if site >= 0 else ContactSite.NONE
        fc_yc = self.push[d.Y0, i] - self.mem[d.Y_FIRST, i]
        if self.error[i]:
            return FingerResult(p.finger, Ending.NO_CONTACT, first, fc_yc, 0.0, 0.0, 0.0, (), path, Status.ERROR,
                                self.error[i])
        travel, th1, th2, t1, p1x, p1y, beta1, t2, tip, p2x, p2y, beta2, cy, lever_before = self.final[i]
        why = EngineEnding(int(self.flags[d.WHY, i]))
        if why is EngineEnding.DRIVE_JAM and pressed_into_face(bool(t1 and not t2), math.hypot(p1x, p1y),
                                                               float(lever_before), float(cy - p.r)):
            why = EngineEnding.PRESSED_AT_BASE
        ending, message = ending_message(why, self.engine, p.design)
        if ending is Ending.NO_CONTACT:
            return FingerResult(p.finger, ending, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, (), path,
                                message=message)
        contacts = []
        if t1:
            contacts.append(ContactPoint(ContactSite.LINK1, float(sign * p1x), float(p1y), float(beta1)))
        if t2:
            contacts.append(ContactPoint(ContactSite.TIP if tip else ContactSite.LINK2, float(sign * p2x), float(p2y),
                                         float(beta2)))
        return FingerResult(p.finger, ending, first, float(fc_yc), float(travel), float(th1), float(th2),
                            tuple(contacts), path, message=message, snaps=self._snaps(i))

    def _snaps(self, i: int) -> tuple[SnapEvent, ...]:
        """Slot i's recorded snaps (travel since first contact, deflections before and after, landing state,
        travel where the finger had settled)."""
        return tuple(SnapEvent(float(y), float(a1), float(a2), float(b1), float(b2), state_of(s), float(ys))
                     for y, a1, a2, b1, b2, s, ys in self.snaps[i, :self.nsnaps[i]])


def _time_limit(p: _Push, e: EngineOptions, actuates: bool) -> float:
    """A push's simulated-time bound [s]: twice the time to cover start gap and travel limit, plus, with
    actuate, the joint-2 motor's ramp to jam_force. Only a push that stops advancing without jamming
    reaches it (an engine error, never a hang)."""
    speed = p.scenario.push_speed
    ramp = e.jam_force / (p.design.k2 * speed) if actuates else 0.0
    return 2.0 * (e.start_gap + p.scenario.travel_limit) / speed + ramp


def _pushes_of(t: int, spec: Spec, engine: EngineOptions) -> tuple[list[_Push], dict[Finger, FingerResult]]:
    """Trial t's pushes to simulate, and its finger results geometry already decides (no contact)."""
    design, obj, scenario = spec
    engine.check_object(obj)
    pushes, decided = [], {}
    for finger, x in ((Finger.RIGHT, obj.xc), (Finger.LEFT, -obj.xc)):
        yc, _ = first_contact(design, obj.r, x)
        if math.isfinite(yc):
            pushes.append(_Push(t, finger, design, obj.r, x, scenario, yc + engine.start_gap))
        else:
            decided[finger] = _no_contact(finger, engine, design)
    return pushes, decided


def run_trials(specs: Iterable[Spec] | TrialQueue, engine: EngineOptions | None = None, nthread: int = 0,
               max_sims: int = MAX_SIMS, plain: bool = False, stats: dict | None = None,
               batch: BatchFactory | None = None, backend: str = BACKEND,
               path_pack: PathPack | None = None) -> Iterator[list[TrialResult]]:
    """Run trials on one batch of slots; yield each group of trials as soon as both their pushes have ended.

    specs: (design, object, scenario) triples, or a TrialQueue, read as slots
        free up: trials put on it while the results are consumed run in the same
        batch; the run ends when it is empty and nothing runs. nthread: batch
        threads (0: all CPUs).
    max_sims: batch slots; a slot takes the next push as soon as its push ends.
    plain: run each push alone in a Python loop over mj_step instead (the reference).
    batch, backend: another engine implementation's batch (see BatchFactory) and the backend
        name its results carry (default: MuJoCo's C engine, ``BACKEND``).
    path_pack: makes each push's path from its recorded columns as the push ends (see PathPack); None: the
        full path.
    stats: if given, ``stats['steps']`` accumulates the substeps simulated,
        ``stats['capacity']`` the substeps a full batch would have simulated in
        the same control steps, ``stats['step_s']`` the wall time in the batch's step calls, and, where the
        caller put a dict at
        ``stats['push_steps']``, it gets each push's substeps by (trial, finger)
        (trial: the spec's index in the order read).
    The engine behaves physically under either ``Scenario.jam_rule``: the option
    does not change an engine push (its finger snaps by its own dynamics, and the
    snaps are recorded), though it stays in the scenario and so in the store key.
    Results are bit-identical at any thread count and slot count (each slot is
    reset before its push, and detection only reads its own rows), and to ``plain``.
    """
    engine = engine or EngineOptions()
    queue = specs if isinstance(specs, TrialQueue) else TrialQueue(specs)
    trials: dict[int, Spec] = {}
    results: dict[int, dict[Finger, FingerResult]] = {}
    waiting: collections.deque[_Push] = collections.deque()
    slots: _Slots | None = None
    size = 1 if plain else max_sims

    def made(t: int) -> TrialResult:
        design, obj, scenario = trials.pop(t)
        done = results.pop(t)
        return TrialResult(backend, design, obj, scenario, done[Finger.RIGHT], done[Finger.LEFT])

    def pull(room: int) -> list[TrialResult]:
        """Read trials until room pushes wait (or the queue is empty); return the trials geometry decides."""
        decided = []
        while len(waiting) < room:
            spec = queue.take()
            if spec is None:
                break
            t = next(ids)
            trials[t] = spec
            pushes, results[t] = _pushes_of(t, spec, engine)
            waiting.extend(pushes)
            if not pushes:
                decided.append(made(t))
        return decided

    ids = itertools.count()
    while True:
        free = None if slots is None else slots.free()
        # a trial stays in the queue, where its consumer may still withdraw it, until free slots can take it
        ready = pull(size if free is None else free.size)
        if ready:
            yield ready
            continue  # the consumer may have queued more
        if not waiting and (free is None or free.size == size):  # nothing waits and nothing runs
            return
        if slots is None:
            p = waiting[0]
            slots = _Slots(size, finger_model(p.design, p.r, p.scenario, engine), engine, nthread, plain=plain, batch=batch,
                           path_pack=path_pack)
            free = slots.free()
        running = size - free.size
        # slots are refilled a few dozen at a time (each refill hands the batch every slot's model), or with
        # whatever waits once the queue is empty
        if free.size and waiting and (free.size >= min(size // REFILL_SHARE, running + 1) or not len(queue)):
            take = [waiting.popleft() for _ in range(min(free.size, len(waiting)))]
            slots.load(free[:len(take)], take)
        steps, step_s = slots.steps, slots.step_s
        ended = slots.step()
        if stats is not None and slots.steps > steps:
            stats["steps"] = stats.get("steps", 0) + slots.steps - steps
            stats["capacity"] = stats.get("capacity", 0) + size * engine.check_every
            stats["step_s"] = stats.get("step_s", 0.0) + slots.step_s - step_s
        ready = []
        for s in ended:
            p = slots.pushes[s]
            results[p.trial][p.finger] = slots.result(s)
            if stats is not None and "push_steps" in stats:
                stats["push_steps"][p.trial, p.finger] = int(slots.flags[detect.AGE, s]) * engine.check_every
            if len(results[p.trial]) == 2:
                ready.append(made(p.trial))
        if ready:
            yield ready
