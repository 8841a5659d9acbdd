"""The quasi-static push in the engine, many finger pushes at once on ``mujoco.batch.Batch``.

A trial is two finger pushes: the right finger at xc and the left finger,
simulated as the right finger at -xc (mirror symmetry; the fingers never
interact). A push whose object geometry proves no contact (the line x = xc
misses the rest finger, :func:`models.approach.first_contact`) is not
simulated. Every other push starts with the object ``start_gap`` above its
first contact and the base already at the push speed, and is classified every
control step (``check_every`` substeps) from the contact sensors, vectorised
over the simulations still running (:mod:`sim.contacts`). It ends at once when
its outcome is decided:

- two-point contact: link 1 and link 2 (or the tip) touch the object (within
  ``touch_margin``, each having pressed on it at least once);
- deflection limit: ``a1 <= limit_tol`` (joint 1's soft range), or the object
  touches the face while touching the finger;
- released: no contact for ``release_travel`` of travel after contact;
- jammed: the base drive needs its force bound ``jam_force`` (it saturates);
  with ``actuate``, the joint-2 motor needs more than ``jam_force`` torque;
- no contact: the object reaches the face without touching the finger.

Engine health: a non-finite state, a MuJoCo warning, a penetration beyond
``penetration_tol`` or a travel beyond the scenario's travel limit ends the
push with ``Status.ERROR`` and the reason, never with an outcome.

Sensor values are those of the last substep's forward pass (one substep behind
qpos, as with ``mj_step``); the lag is ``push_speed * timestep`` of travel.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from compliant_grasp.models import (
    ContactPoint, ContactSite, EngineOptions, Ending, Finger, FingerDesign, FingerPath, FingerResult,
    GraspObject, Link1Policy, Scenario, Status, TrialResult,
)
from compliant_grasp.models.approach import first_contact

from .contacts import STATE_CODES, Contacts, classify
from .model import finger_model, layout

BACKEND = "engine"
RELEASE_TRAVEL = 0.02  # travel without contact after which a contact counts as lost [l]
PATH_TRAVEL = 0.005  # travel between two recorded path points at the slowest push of a chunk [l]
PATH_ROWS = 2000  # recorded path points per push, at most
MAX_SIMS = 2048  # simulations per batch

Spec = tuple[FingerDesign, GraspObject, Scenario]

_APPROACH, _PUSH, _ACTUATE, _DONE = 0, 1, 2, 3
_ENDINGS = (Ending.TWO_POINT, Ending.DEFLECTION_LIMIT, Ending.RELEASED, Ending.JAMMED, Ending.NO_CONTACT)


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


def _no_contact(finger: Finger) -> FingerResult:
    return FingerResult(finger, Ending.NO_CONTACT, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, ())


class _Chunk:
    """A batch of pushes stepped together; detection on bound arrays, no per-simulation work per step."""

    def __init__(self, pushes: list[_Push], engine: EngineOptions, nthread: int, plain: bool = False):
        self.pushes = pushes
        self.engine = engine
        models = [finger_model(p.design, p.r, p.scenario, engine) for p in pushes]
        self.lay = layout(models[0])
        n = len(pushes)
        self.batch = _PlainData(models[0]) if plain else mjbatch.Batch(models[0], n, nthread)
        self.batch.set_models(models)
        self.batch.reset()
        b = self.batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.time, self.mocap = b.bind("time"), b.bind("mocap_pos")
        self.sensordata = b.bind("sensordata")
        f = lambda get: np.array([get(p) for p in pushes], dtype=float)  # noqa: E731
        self.phi1 = f(lambda p: p.design.phi1)
        self.phi2 = f(lambda p: p.design.phi2)
        self.k2 = f(lambda p: p.design.k2)
        self.r = f(lambda p: p.r)
        self.x = f(lambda p: p.x)
        self.y0 = f(lambda p: p.y0)
        self.mu = f(lambda p: p.scenario.mu)
        self.speed = f(lambda p: p.scenario.push_speed)
        self.travel_limit = f(lambda p: p.scenario.travel_limit)
        self.actuate = np.array([p.scenario.link1_policy is Link1Policy.ACTUATE for p in pushes])
        self.mocap[:, 0, :] = np.stack([self.x, self.y0, np.zeros(n)], axis=1)
        self.qvel[:, self.lay.base_q] = self.speed
        self.ctrl[:, self.lay.base_u] = self.speed
        self.batch.forward()
        self.phase = np.full(n, _APPROACH, dtype=np.int8)
        self.ending = np.full(n, -1, dtype=np.int8)
        self.error = [""] * n
        self.y_first = np.full(n, np.nan)
        self.t_act = np.zeros(n)
        self.last_touch = np.zeros(n)
        self.pressed1 = np.zeros(n, dtype=bool)  # link 1 / link 2 has pressed on the object since the start
        self.pressed2 = np.zeros(n, dtype=bool)
        self.first_site = [ContactSite.NONE] * n
        self.final = [None] * n
        per_check = min(self.speed) * engine.timestep * engine.check_every
        self.path_every = max(1, int(round(PATH_TRAVEL / per_check)))  # control steps between path points
        cap = int(max(self.travel_limit) / (per_check * self.path_every)) + 4
        self.path = np.full((n, min(cap, PATH_ROWS), 8), np.nan)
        self.npath = np.zeros(n, dtype=np.int64)
        self.ncheck = 0
        self.steps = 0  # substeps simulated, all simulations together

    def run(self) -> Iterator[list[int]]:
        """Step until every push ends; yield the indices of the pushes that ended at each control step."""
        e = self.engine
        while True:
            ids = np.flatnonzero(self.phase != _DONE)
            if ids.size == 0:
                return
            self.steps += ids.size * e.check_every
            try:
                self.batch.step(ids.astype(np.int32), nstep=e.check_every)
            except mjbatch.SimulationError as err:
                for i in err.ids:
                    self._fail(int(i), f"MuJoCo error: {self.batch.error(int(i))}")
                ids = ids[self.phase[ids] != _DONE]
            self.ncheck += 1
            done = self._check(ids)
            if done:
                yield done

    def _fail(self, i: int, reason: str) -> None:
        self.phase[i] = _DONE
        self.error[i] = reason

    def _check(self, ids: np.ndarray) -> list[int]:
        e, lay = self.engine, self.lay
        q, qv, sd = self.qpos[ids], self.qvel[ids], self.sensordata[ids]
        y = q[:, lay.base_q]
        centre = np.stack([self.x[ids], self.y0[ids] - y], axis=1)
        c = classify(sd, q, lay, self.phi1[ids], self.phi2[ids], centre, self.r[ids], self.k2[ids])
        touch = c.touch1 | c.touch2
        phase = self.phase[ids]
        warn = self.batch.warning[ids, :, 0].sum(axis=1) > 0
        finite = np.isfinite(q).all(axis=1) & np.isfinite(qv).all(axis=1) & np.isfinite(sd).all(axis=1)

        # first contact (a link actually on the object, not just inside the margin band):
        # the push starts; with 'actuate', a link-1 first contact stops the base
        start = (phase == _APPROACH) & (c.pressed1 | c.pressed2)
        for j in np.flatnonzero(start):
            i = ids[j]
            self.y_first[i] = y[j]
            self.first_site[i] = ContactSite.LINK1 if c.pressed1[j] and not c.pressed2[j] else (
                ContactSite.TIP if c.tip[j] else ContactSite.LINK2)
            self.phase[i] = _PUSH
            if self.actuate[i] and self.first_site[i] is ContactSite.LINK1:
                self.phase[i] = _ACTUATE
                self.t_act[i] = self.time[i]
                self.ctrl[i, lay.base_u] = 0.0
        phase = self.phase[ids]
        self.last_touch[ids[touch]] = y[touch]
        self.pressed1[ids] |= c.pressed1
        self.pressed2[ids] |= c.pressed2
        acting = phase == _ACTUATE
        if acting.any():
            k = ids[acting]
            self.ctrl[k, lay.motor_u] = self.k2[k] * (self.speed[k] / 1.0) * (self.time[k] - self.t_act[k])

        # two-point contact: both links within the touch band, and each has pressed on the
        # object at least once (the band bridges lift-off; it must not anticipate an arrival)
        two_point = c.touch1 & c.touch2 & self.pressed1[ids] & self.pressed2[ids]
        travel = y - self.y_first[ids]
        ending = np.full(ids.size, -1, dtype=np.int8)
        pushing = phase == _PUSH
        started = pushing | acting
        released = started & ~touch & (y - self.last_touch[ids] > RELEASE_TRAVEL)
        folded = acting & (c.a2 - c.a1 >= math.pi)
        limit = pushing & ((c.a1 <= e.limit_tol) | c.face)
        jam = pushing & (np.abs(sd[:, lay.drive_force]) >= (1 - 1e-9) * e.jam_force)
        jam |= acting & (self.ctrl[ids, lay.motor_u] > e.jam_force)
        for code, mask in ((Ending.NO_CONTACT, (phase == _APPROACH) & (c.face | (centre[:, 1] - self.r[ids] <= 0))),
                           (Ending.RELEASED, released | folded), (Ending.JAMMED, jam),
                           (Ending.DEFLECTION_LIMIT, limit), (Ending.TWO_POINT, started & two_point)):
            ending[mask] = _ENDINGS.index(code)
        errors = {
            "non-finite state": ~finite,
            "MuJoCo warning": warn,
            f"penetration beyond penetration_tol={e.penetration_tol:g} l": c.pen > e.penetration_tol,
            "travel limit reached": started & (travel > self.travel_limit[ids]),
        }

        rec = started & ((self.ncheck % self.path_every == 0) | (ending >= 0))
        for mask in errors.values():
            rec &= ~mask
        if rec.any():
            self._record(ids[rec], travel, q, c, rec, actuating=acting[rec])

        bad = np.zeros(ids.size, dtype=bool)
        for mask in errors.values():
            bad |= mask
        finished = []
        # Python work only for the pushes that end at this control step
        for j in np.flatnonzero(bad | (ending >= 0)):
            i = int(ids[j])
            if bad[j]:
                why = next(why for why, mask in errors.items() if mask[j])
                self._fail(i, why + (f" (warnings: {self._warnings(i)})" if warn[j] else ""))
            else:
                self.phase[i] = _DONE
                self.ending[i] = ending[j]
                self.final[i] = self._final(j, i, c, q, travel)
            finished.append(i)
        return finished

    def _warnings(self, i: int) -> str:
        counts = self.batch.warning[i, :, 0]
        return ", ".join(f"{mujoco.mjtWarning(k).name}={int(v)}" for k, v in enumerate(counts) if v)

    def _record(self, rows, travel, q, c, mask, actuating) -> None:
        lay = self.lay
        slot = self.npath[rows]
        keep = slot < self.path.shape[1]
        rows, slot = rows[keep], slot[keep]
        sub = _select(c, np.flatnonzero(mask)[keep])
        codes = sub.state_codes(self.mu[rows], actuating[keep])
        p = np.where(sub.touch2[:, None], sub.p2, sub.p1)
        fn = np.where(sub.touch2, sub.fn2, sub.fn1)
        ft = np.where(sub.touch2, sub.ft2, sub.ft1)
        qk = q[mask][keep]
        self.path[rows, slot] = np.stack([travel[mask][keep], qk[:, lay.j1_q], qk[:, lay.j2_q], codes,
                                          p[:, 0], p[:, 1], fn, ft], axis=1)
        self.npath[rows] += 1

    def _final(self, j, i, c, q, travel):
        pts = []
        if c.touch1[j]:
            pts.append((ContactSite.LINK1, c.p1[j], c.beta1[j]))
        if c.touch2[j]:
            pts.append((ContactSite.TIP if c.tip[j] else ContactSite.LINK2, c.p2[j], c.beta2[j]))
        return travel[j], q[j, self.lay.j1_q], q[j, self.lay.j2_q], pts

    def result(self, i: int) -> FingerResult:
        p = self.pushes[i]
        sign = 1.0 if p.finger is Finger.RIGHT else -1.0
        rows = self.path[i, :self.npath[i]]
        path = FingerPath(rows[:, 0], rows[:, 1], rows[:, 2], tuple(STATE_CODES[int(s)].value for s in rows[:, 3]),
                          sign * rows[:, 4], rows[:, 5], rows[:, 6], rows[:, 7])
        fc_yc = self.y0[i] - self.y_first[i]
        if self.error[i]:
            return FingerResult(p.finger, Ending.NO_CONTACT, self.first_site[i], fc_yc, 0.0, 0.0, 0.0, (), path,
                                Status.ERROR, self.error[i])
        ending = _ENDINGS[self.ending[i]]
        if ending is Ending.NO_CONTACT:
            return FingerResult(p.finger, ending, ContactSite.NONE, math.nan, 0.0, 0.0, 0.0, (), path)
        travel, th1, th2, pts = self.final[i]
        contacts = tuple(ContactPoint(site, float(sign * pt[0]), float(pt[1]), float(beta)) for site, pt, beta in pts)
        return FingerResult(p.finger, ending, self.first_site[i], float(fc_yc), float(travel), float(th1), float(th2),
                            contacts, path)


class _PlainData:
    """One simulation on a plain MjData, with the part of Batch's interface the driver uses.

    Stepping is a Python loop over ``mujoco.mj_step``: the slow reference the
    batch is checked and benchmarked against.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        self._time = np.zeros(1)

    def set_models(self, models) -> None:
        (self.model,) = models
        self.data = mujoco.MjData(self.model)

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    def bind(self, name: str) -> np.ndarray:
        return self._time if name == "time" else getattr(self.data, name)[None]

    @property
    def warning(self) -> np.ndarray:
        return np.array([[[w.number, w.lastinfo] for w in self.data.warning]], dtype=float)

    def step(self, ids, nstep: int = 1) -> None:
        for _ in range(nstep):
            mujoco.mj_step(self.model, self.data)
        self._time[0] = self.data.time

    def error(self, sim: int) -> str:
        return ""


def _select(c: Contacts, rows: np.ndarray) -> Contacts:
    """Some rows of a classification."""
    return Contacts(**{k: getattr(c, k)[rows] for k in Contacts.__dataclass_fields__})


def _pushes(specs: Sequence[Spec], engine: EngineOptions) -> tuple[list[_Push], dict[tuple[int, Finger], FingerResult]]:
    """The pushes to simulate, and the finger results geometry already decides (no contact)."""
    pushes, decided = [], {}
    for t, (design, obj, scenario) in enumerate(specs):
        engine.check_object(obj)
        for finger, x in ((Finger.RIGHT, obj.xc), (Finger.LEFT, -obj.xc)):
            yc, _ = first_contact(design, obj.r, x)
            if math.isfinite(yc):
                pushes.append(_Push(t, finger, design, obj.r, x, scenario, yc + engine.start_gap))
            else:
                decided[(t, finger)] = _no_contact(finger)
    return pushes, decided


def run_trials(specs: Iterable[Spec], engine: EngineOptions | None = None, nthread: int = 0,
               max_sims: int = MAX_SIMS, plain: bool = False, stats: dict | None = None) -> Iterator[list[TrialResult]]:
    """Run trials on the batch; yield each group of trials as soon as both their pushes have ended.

    specs: (design, object, scenario) triples. nthread: batch threads (0: all CPUs).
    plain: run each push alone in a Python loop over mj_step instead (the reference).
    stats: if given, ``stats['steps']`` accumulates the substeps simulated.
    Results are bit-identical at any thread count and chunking (each simulation
    is independent, and detection only reads its own rows), and to ``plain``.
    """
    engine = engine or EngineOptions()
    specs = list(specs)
    pushes, decided = _pushes(specs, engine)
    waiting = {}
    for t in range(len(specs)):
        waiting[t] = 2 - sum((t, f) in decided for f in Finger)

    def made(t):
        design, obj, scenario = specs[t]
        return TrialResult(BACKEND, design, obj, scenario, decided[(t, Finger.RIGHT)], decided[(t, Finger.LEFT)])

    ready = [made(t) for t, w in waiting.items() if w == 0]
    if ready:
        yield ready
    size = 1 if plain else max_sims
    for start in range(0, len(pushes), size):
        chunk = _Chunk(pushes[start:start + size], engine, nthread, plain=plain)
        for ended in _counted(chunk, stats):
            ready = []
            for i in ended:
                p = chunk.pushes[i]
                decided[(p.trial, p.finger)] = chunk.result(i)
                waiting[p.trial] -= 1
                if waiting[p.trial] == 0:
                    ready.append(made(p.trial))
            if ready:
                yield ready


def _counted(chunk: _Chunk, stats: dict | None) -> Iterator[list[int]]:
    steps = 0
    for ended in chunk.run():
        if stats is not None:
            stats["steps"] = stats.get("steps", 0) + chunk.steps - steps
            steps = chunk.steps
        yield ended
